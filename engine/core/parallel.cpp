#include "engine/core/parallel.h"

#include <exception>
#include <thread>
#include <vector>

namespace subflow {

void run_chunks(int chunks, const std::function<void(int chunk)>& work) {
  if (chunks <= 1) {
    if (chunks == 1) work(0);
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(chunks));
  auto guarded = [&](int c) {
    try {
      work(c);
    } catch (...) {
      errors[static_cast<std::size_t>(c)] = std::current_exception();
    }
  };
  {
    std::vector<std::jthread> others;
    others.reserve(static_cast<std::size_t>(chunks - 1));
    for (int c = 1; c < chunks; ++c) others.emplace_back(guarded, c);
    guarded(0);
  }  // joins
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace subflow
