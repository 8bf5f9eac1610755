#include "api/static_site.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "api/routes.h"

namespace subflow {
namespace {

namespace fs = std::filesystem;

/// A small built site in a scratch folder: index.html, a hashed asset, a nested folder, a
/// dotfile, and a secret file beside the root that no request may reach.
class StaticSite : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / ("subflow-site-" + std::to_string(std::random_device{}()));
    root_ = base_ / "dist";
    fs::create_directories(root_ / "assets");
    fs::create_directories(root_ / "docs");
    write(root_ / "index.html", "<!doctype html><title>Subflow</title>");
    write(root_ / "assets" / "index-3f2a1b.js", "console.log(1)");
    write(root_ / "assets" / "style-9c8d.CSS", "body{}");
    write(root_ / "docs" / "index.html", "docs");
    write(root_ / "logo.svg", "<svg/>");
    write(root_ / "module.wasm", "\0asm");
    write(root_ / ".env", "SECRET=1");
    write(base_ / "secret.txt", "top secret");
  }
  void TearDown() override { fs::remove_all(base_); }
  static void write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

  fs::path base_, root_;
};

TEST_F(StaticSite, ServesIndexForRootAndFolders) {
  const auto r = serve_site_file(root_, "/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body, "<!doctype html><title>Subflow</title>");
  EXPECT_EQ(r->header("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(r->header("Cache-Control"), "no-cache");  // a rebuilt front-end is seen on reload
  ASSERT_TRUE(serve_site_file(root_, "/docs/"));
  EXPECT_EQ(serve_site_file(root_, "/docs/")->body, "docs");
  EXPECT_EQ(serve_site_file(root_, "/docs")->body, "docs");
  EXPECT_TRUE(site_available(root_));
}

TEST_F(StaticSite, ContentTypesAndCachingByName) {
  const auto js = serve_site_file(root_, "/assets/index-3f2a1b.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->header("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(js->header("Cache-Control"), "public, max-age=31536000, immutable");
  EXPECT_EQ(js->header("X-Content-Type-Options"), "nosniff");
  EXPECT_EQ(serve_site_file(root_, "/assets/style-9c8d.CSS")->header("Content-Type"), "text/css; charset=utf-8");
  EXPECT_EQ(serve_site_file(root_, "/logo.svg")->header("Content-Type"), "image/svg+xml");
  EXPECT_EQ(serve_site_file(root_, "/logo.svg")->header("Cache-Control"), "no-cache");
  EXPECT_EQ(serve_site_file(root_, "/module.wasm")->header("Content-Type"), "application/wasm");

  EXPECT_EQ(static_content_type("a.json"), "application/json");
  EXPECT_EQ(static_content_type("a.PNG"), "image/png");
  EXPECT_EQ(static_content_type("a.mjs"), "text/javascript; charset=utf-8");
  EXPECT_EQ(static_content_type("a.glb"), "model/gltf-binary");
  EXPECT_EQ(static_content_type("README"), "application/octet-stream");
  EXPECT_EQ(static_content_type("a.unknown"), "application/octet-stream");
}

TEST_F(StaticSite, MissingFilesAndMissingRootAreNotFound) {
  EXPECT_FALSE(serve_site_file(root_, "/nope.js"));
  EXPECT_FALSE(serve_site_file(root_, "/assets/"));  // a folder without index.html
  EXPECT_FALSE(serve_site_file(base_ / "absent", "/"));
  EXPECT_FALSE(serve_site_file("", "/"));
  EXPECT_FALSE(site_available(base_ / "absent"));
  EXPECT_FALSE(site_available(""));
}

TEST_F(StaticSite, TraversalAndHiddenFilesAreRefused) {
  // Request::path is percent-decoded, so "%2e%2e" arrives here as "..".
  EXPECT_FALSE(serve_site_file(root_, "/../secret.txt"));
  EXPECT_FALSE(serve_site_file(root_, "/assets/../../secret.txt"));
  EXPECT_FALSE(serve_site_file(root_, "/./index.html"));
  EXPECT_FALSE(serve_site_file(root_, "/.env"));
  EXPECT_FALSE(serve_site_file(root_, "/..\\secret.txt"));
  EXPECT_FALSE(serve_site_file(root_, std::string("/index.html\0.js", 15)));
  EXPECT_FALSE(serve_site_file(root_, "index.html"));  // not an absolute URL path
  EXPECT_FALSE(is_safe_site_path("/a/../b"));
  EXPECT_TRUE(is_safe_site_path("/a/b..c/d.js"));  // dots inside a name are fine
  EXPECT_TRUE(is_safe_site_path("/"));
}

TEST_F(StaticSite, SymlinksMayNotLeaveTheRoot) {
  std::error_code ec;
  fs::create_symlink(base_ / "secret.txt", root_ / "leak.txt", ec);
  if (ec) GTEST_SKIP() << "no symlinks here: " << ec.message();
  EXPECT_FALSE(serve_site_file(root_, "/leak.txt"));
  fs::create_symlink(root_ / "logo.svg", root_ / "alias.svg");
  EXPECT_TRUE(serve_site_file(root_, "/alias.svg"));  // inside the root: fine
}

TEST_F(StaticSite, ApiServiceServesTheSiteOutsideTheApiOnly) {
  JobRegistry registry{RegistryLimits(2, std::chrono::seconds(60))};
  BasisCache cache{1u << 20};
  ServiceSettings settings;
  settings.web_root = root_.string();
  ApiService api(registry, cache, settings);
  auto get = [&](const std::string& path) {
    Request r;
    r.method = "GET";
    r.path = path;
    return api.handle(r);
  };
  EXPECT_EQ(get("/").body, "<!doctype html><title>Subflow</title>");
  EXPECT_EQ(get("/assets/index-3f2a1b.js").status, 200);
  EXPECT_EQ(get("/nope.js").status, 404);
  EXPECT_EQ(get("/../secret.txt").status, 404);
  EXPECT_EQ(get("/healthz").header("Content-Type"), "application/json");  // the API wins
  EXPECT_EQ(get("/v1/index.html").status, 404);                          // /v1 is never the site

  // Without a built site, "/" is the built-in page that says how to build the front-end.
  ApiService bare(registry, cache, ServiceSettings{});
  Request r;
  r.method = "GET";
  r.path = "/";
  const Response page = bare.handle(r);
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("npm run build"), std::string::npos);
}

}  // namespace
}  // namespace subflow
