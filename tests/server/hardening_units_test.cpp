// The hardening's parts on their own (issue 14): the render cache's byte budget, the render
// pool's bound, the rate limiter's bucket, the request id filter.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>

#include "api/render_cache.h"
#include "server/rate_limiter.h"
#include "server/render_pool.h"
#include "server/request_checks.h"

namespace subflow {
namespace {

using namespace std::chrono_literals;

std::shared_ptr<JobResult> one_quad(const std::string& name) {
  Points X(4, 3);
  X << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  return std::make_shared<JobResult>(Topology::build(4, {Face::quad(0, 1, 2, 3)}), X, name, nlohmann::json::object());
}

TEST(RenderCache, KeepsTheMostRecentRenderingsWithinItsBytes) {
  auto a = one_quad("a"), b = one_quad("b"), c = one_quad("c");
  const std::size_t size = a->render(OutputFormat::Obj, SurfaceKind::Control, 0)->size();
  RenderCache cache(2 * size + size / 2);  // room for two
  const auto ra = cache.get(*a, OutputFormat::Obj, SurfaceKind::Control, 0);
  cache.get(*b, OutputFormat::Obj, SurfaceKind::Control, 0);
  EXPECT_EQ(cache.find(*a, OutputFormat::Obj, SurfaceKind::Control, 0), ra);  // a is now the most recent
  cache.get(*c, OutputFormat::Obj, SurfaceKind::Control, 0);                  // evicts b
  EXPECT_TRUE(cache.find(*a, OutputFormat::Obj, SurfaceKind::Control, 0));
  EXPECT_FALSE(cache.find(*b, OutputFormat::Obj, SurfaceKind::Control, 0));
  EXPECT_TRUE(cache.find(*c, OutputFormat::Obj, SurfaceKind::Control, 0));
  const RenderCache::Stats s = cache.stats();
  EXPECT_EQ(s.entries, 2u);
  EXPECT_LE(s.bytes, cache.byte_limit());
  EXPECT_EQ(s.evictions, 1u);
  // The control mesh has no level: any level is the same rendering.
  EXPECT_EQ(cache.find(*a, OutputFormat::Obj, SurfaceKind::Control, 5), ra);
}

TEST(RenderCache, ARenderingLargerThanTheBudgetIsReturnedButNotKept) {
  auto a = one_quad("a");
  RenderCache cache(16);
  const auto bytes = cache.get(*a, OutputFormat::Obj, SurfaceKind::Control, 0);
  ASSERT_TRUE(bytes);
  EXPECT_GT(bytes->size(), 16u);
  EXPECT_EQ(cache.stats().entries, 0u);
  // While a download holds it, the same buffer is handed out again (no second copy).
  EXPECT_EQ(a->render(OutputFormat::Obj, SurfaceKind::Control, 0), bytes);
}

TEST(JobResult, RenderingsAreNotKeptOnceNobodyHoldsThem) {
  auto a = one_quad("a");
  a->render(OutputFormat::Glb, SurfaceKind::Limit, 2);
  EXPECT_EQ(a->rendered_bytes(), 0u);
  const auto held = a->render(OutputFormat::Glb, SurfaceKind::Limit, 2);
  EXPECT_EQ(a->rendered_bytes(), held->size());
  EXPECT_LE(held->size(), a->estimated_bytes(OutputFormat::Glb, SurfaceKind::Limit, 2));
}

TEST(RenderPool, RefusesBeyondItsThreadsAndQueue) {
  RenderPool pool(1, 1);
  std::mutex m;
  std::condition_variable cv;
  bool release = false;
  std::atomic<int> ran{0};
  auto blocker = [&] {
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return release; });
    ++ran;
  };
  EXPECT_TRUE(pool.try_post(blocker));  // runs
  std::this_thread::sleep_for(50ms);
  EXPECT_TRUE(pool.try_post([&] { ++ran; }));   // waits
  EXPECT_FALSE(pool.try_post([&] { ++ran; }));  // full
  {
    std::lock_guard lock(m);
    release = true;
  }
  cv.notify_all();
  for (int i = 0; i < 200 && ran < 2; ++i) std::this_thread::sleep_for(5ms);
  EXPECT_EQ(ran, 2);
  EXPECT_TRUE(pool.try_post([&] { ++ran; }));
  pool.stop();
  EXPECT_FALSE(pool.try_post([&] { ++ran; }));
}

TEST(RateLimiter, TokenBucketPerClient) {
  RateLimiter limiter(2, 3);
  const auto t0 = RateLimiter::Clock::now();
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(limiter.take("a", t0));
  const auto wait = limiter.take("a", t0);
  ASSERT_TRUE(wait);
  EXPECT_EQ(*wait, 1);
  EXPECT_FALSE(limiter.take("b", t0));                                       // another client
  EXPECT_FALSE(limiter.take("a", t0 + std::chrono::milliseconds(500)));      // one token back
  EXPECT_TRUE(limiter.take("a", t0 + std::chrono::milliseconds(510)));
  RateLimiter off(0, 0);
  for (int i = 0; i < 1000; ++i) EXPECT_FALSE(off.take("a", t0));
}

TEST(RequestChecks, RequestIdsThatCouldForgeLogFieldsAreReplaced) {
  EXPECT_EQ(request_id_for("abc-DEF_1.2:3", 7), "abc-DEF_1.2:3");
  EXPECT_EQ(request_id_for("", 7), "0000000000000007");
  EXPECT_EQ(request_id_for("a b", 7), "0000000000000007");
  EXPECT_EQ(request_id_for("a\nlevel=error", 7), "0000000000000007");
  EXPECT_EQ(request_id_for(std::string(65, 'x'), 7), "0000000000000007");
  EXPECT_EQ(request_id_for(std::string(64, 'x'), 7), std::string(64, 'x'));
}

}  // namespace
}  // namespace subflow
