#include "engine/core/parallel.h"

#include <exception>
#include <numeric>
#include <thread>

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

std::vector<int> balanced_bounds(std::span<const double> cost, int parts) {
  if (parts < 1) parts = 1;
  const int n = static_cast<int>(cost.size());
  const double total = std::accumulate(cost.begin(), cost.end(), 0.0);
  std::vector<int> bounds(static_cast<std::size_t>(parts) + 1, n);
  bounds[0] = 0;
  double sum = 0;
  int i = 0;
  for (int c = 1; c < parts; ++c) {
    const double target = total * c / parts;
    while (i < n && sum + 0.5 * cost[static_cast<std::size_t>(i)] < target) sum += cost[static_cast<std::size_t>(i++)];
    bounds[static_cast<std::size_t>(c)] = i;
  }
  return bounds;
}

}  // namespace subflow
