// What the wire may carry (issue 14): message framing and Host per RFC 9112, request ids safe
// to log, event streams over HTTP/1.0 without chunked coding.

#include "tests/server/hardening_fixture.h"

namespace subflow {
namespace {

using namespace testing_support;

class FramingTest : public HardeningTest {
 protected:
  void SetUp() override { start(base_config()); }
};

TEST_F(FramingTest, TransferEncodingOtherThanChunkedOrWithContentLengthIsRefused) {
  // RFC 9112 §6.1/§6.3: two parsers could disagree about where this body ends (smuggling).
  const std::string job = catenoid_job(2);
  const std::string both = raw_exchange(port_, "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                                               "Transfer-Encoding: xchunked\r\nContent-Length: " +
                                                   std::to_string(job.size()) + "\r\n\r\n" + job);
  EXPECT_EQ(status_of(both), 400) << both;
  const std::string chunked_too = raw_exchange(port_, "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n"
                                                      "Content-Length: 5\r\n\r\n0\r\n\r\n");
  EXPECT_EQ(status_of(chunked_too), 400) << chunked_too;
  const std::string gzip = raw_exchange(port_, "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: gzip, chunked\r\n\r\n0\r\n\r\n");
  EXPECT_EQ(status_of(gzip), 501) << gzip;
  const std::string chunked = raw_exchange(port_, "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                                                  "Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n2\r\n{}\r\n0\r\n\r\n");
  EXPECT_EQ(status_of(chunked), 400) << chunked;  // a valid chunked body: an invalid job, not bad framing
  EXPECT_NE(chunked.find("invalid"), std::string::npos) << chunked;
  EXPECT_EQ(get("/healthz").status, 200);
}

TEST_F(FramingTest, HostIsRequiredOnHttp11AndMustNotRepeat) {
  EXPECT_EQ(status_of(raw_exchange(port_, "GET /v1/info HTTP/1.1\r\nConnection: close\r\n\r\n")), 400);
  EXPECT_EQ(status_of(raw_exchange(port_, "GET /v1/info HTTP/1.1\r\nHost: a\r\nHost: b\r\nConnection: close\r\n\r\n")), 400);
  EXPECT_EQ(status_of(raw_exchange(port_, "GET /v1/info HTTP/1.0\r\nHost: a\r\nHost: b\r\n\r\n")), 400);
  EXPECT_EQ(status_of(raw_exchange(port_, "GET /v1/info HTTP/1.0\r\n\r\n")), 200);
  EXPECT_EQ(status_of(raw_exchange(port_, "GET /v1/info HTTP/1.1\r\nHost: a\r\nConnection: close\r\n\r\n")), 200);
}

TEST_F(FramingTest, RequestIdIsEchoedOnlyWhenSafeToLog) {
  EXPECT_EQ(request(http::verb::get, "/v1/info", "", {{"X-Request-Id", "abc-1.2:3_x"}}).headers.at("x-request-id"), "abc-1.2:3_x");
  for (const std::string& bad : {std::string("a b"), std::string("x\" level=error msg=\"forged"), std::string(65, 'a'),
                                std::string("caf\xc3\xa9"), std::string("a\tb")}) {
    const std::string reply = raw_exchange(port_, "GET /v1/info HTTP/1.1\r\nHost: x\r\nConnection: close\r\nX-Request-Id: " + bad + "\r\n\r\n");
    EXPECT_EQ(status_of(reply), 200) << bad;
    const std::size_t at = reply.find("X-Request-Id: ");
    ASSERT_NE(at, std::string::npos);
    const std::string echoed = reply.substr(at + 14, reply.find("\r\n", at) - at - 14);
    EXPECT_NE(echoed, bad);
    EXPECT_EQ(echoed.size(), 16u) << echoed;  // a generated id
  }
}

TEST_F(FramingTest, BytesThatAreNotUtf8InAHeaderGetA4xxNever500) {
  const std::string reply = raw_exchange(port_, "POST /v1/jobs HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Type: \xff\xfe/json\r\n"
                                                "Content-Length: 2\r\n\r\n{}");
  EXPECT_GE(status_of(reply), 400) << reply;
  EXPECT_LT(status_of(reply), 500) << reply;
  EXPECT_EQ(get("/healthz").status, 200);
}

TEST_F(FramingTest, EventStreamOverHttp10IsNotChunked) {
  const std::string id = submit(catenoid_job(3));
  ASSERT_EQ(wait_state(id, "succeeded").at("state"), "succeeded");
  const std::string reply = raw_exchange(port_, "GET /v1/jobs/" + id + "/events HTTP/1.0\r\n\r\n");
  EXPECT_EQ(status_of(reply), 200) << reply;
  const std::size_t header_end = reply.find("\r\n\r\n");
  ASSERT_NE(header_end, std::string::npos);
  const std::string head = reply.substr(0, header_end), body = reply.substr(header_end + 4);
  EXPECT_EQ(head.find("chunked"), std::string::npos) << head;
  EXPECT_EQ(head.rfind("HTTP/1.0 200", 0), 0u) << head;
  EXPECT_EQ(body.rfind("id: ", 0), 0u) << body.substr(0, 40);  // raw event text, no chunk size line
  EXPECT_NE(body.find("event: done"), std::string::npos);
}

}  // namespace
}  // namespace subflow
