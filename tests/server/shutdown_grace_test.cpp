// Graceful shutdown (issue 14): during the grace period reads go on (status, results of jobs
// that finish meanwhile, events, health), new jobs and /readyz get 503; streams end with `done`.

#include "tests/server/hardening_fixture.h"
#include "tests/sanitizers.h"

namespace subflow {
namespace {

using namespace testing_support;

TEST_F(HardeningTest, DuringTheGraceReadsAreServedAndFinishedResultsDownload) {
  // Its steps race an 8 s grace: under the sanitizers in a parallel run, the reads after the
  // quick job can come after the server stopped listening. The Release run makes the checks.
  if (testing_support::kAddressSanitizer) GTEST_SKIP() << "timed against the grace period; too slow under the sanitizers";
  ServerConfig c = base_config();
  c.shutdown_grace = 8s;  // room for the quick job under the sanitizers too
  start(c);
  const std::string slow = submit(catenoid_job(0, "slow"));
  ASSERT_EQ(wait_state(slow, "running").at("state"), "running");
  const std::string quick = submit(catenoid_job(20, "quick"));  // ~0.2 s (seconds under ASan)
  ASSERT_EQ(wait_state(quick, "running").at("state"), "running");
  // Stop only once the quick job is past its basis-table build (seconds under the sanitizers,
  // while the slow job builds the same table), so its remaining steps fit in the grace.
  for (auto until = std::chrono::steady_clock::now() + 30s;
       get("/v1/jobs/" + quick).json_body().at("progress").at("step").get<int>() < 1 && std::chrono::steady_clock::now() < until;)
    std::this_thread::sleep_for(10ms);
  std::jthread stopper([&] { server_->stop(); });  // joined even if a request below throws
  std::this_thread::sleep_for(200ms);
  const HttpReply post = request(http::verb::post, "/v1/jobs", catenoid_job(2));
  EXPECT_EQ(post.status, 503);
  EXPECT_NE(post.body.find("shutting-down"), std::string::npos) << post.body;
  EXPECT_EQ(get("/readyz").status, 503);
  EXPECT_EQ(get("/healthz").status, 200);
  EXPECT_EQ(get("/metrics").status, 200);
  EXPECT_EQ(wait_state(quick, "succeeded", 10s).at("state"), "succeeded");
  const HttpReply result = get("/v1/jobs/" + quick + "/result?level=2");
  EXPECT_EQ(result.status, 200);
  EXPECT_GT(result.body.size(), 1000u);
  // The slow job runs until the grace ends and is cancelled; its stream ends with `done`.
  const std::string events = raw_exchange(port_, "GET /v1/jobs/" + slow + "/events HTTP/1.0\r\n\r\n");
  EXPECT_NE(events.find("event: done"), std::string::npos);
  EXPECT_NE(events.find("cancelled"), std::string::npos);
}

}  // namespace
}  // namespace subflow
