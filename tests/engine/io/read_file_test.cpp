#include "engine/io/read_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace subflow {
namespace {

TEST(ReadFile, ReturnsTheBytesExactlyAndNamesAMissingFile) {
  const auto path = std::filesystem::temp_directory_path() / "subflow_read_file_test.bin";
  const std::string bytes("a\0b\r\nc\xff", 7);  // a NUL, a CRLF and a high byte survive
  std::ofstream(path, std::ios::binary) << bytes;
  EXPECT_EQ(read_file(path), bytes);
  std::filesystem::remove(path);
  try {
    (void)read_file(path);
    FAIL() << "a missing file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace subflow
