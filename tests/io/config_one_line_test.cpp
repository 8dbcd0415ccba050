// Rejections of the config loader are one line (issue 8): config_fuzz found a
// file whose toml++ error quotes the newline it "saw", which split the message.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "comanip/io/config.hpp"
#include "comanip/io/scenarios.hpp"
#include "problems/messages.hpp"

namespace {

using comanip::Config;
using comanip::testing::message_of;

void expect_one_line(const std::string& m, const std::string& needle) {
  EXPECT_NE(m, "no exception");
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_EQ(m.find('\r'), std::string::npos) << m;
  EXPECT_NE(m.find(needle), std::string::npos) << "'" << needle << "' not in: " << m;
}

TEST(ConfigOneLine, FuzzFindingNewlineQuotedByTheTomlParser) {
  const std::string path = std::string(COMANIP_SOURCE_DIR) + "/fuzz/corpus/config/finding-newline-in-toml-error";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path;
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  Config c = comanip::scenario("fig8");
  expect_one_line(message_of([&] { comanip::apply_toml_string(c, text, "f.toml"); }), "f.toml:12: malformed TOML");
  expect_one_line(message_of([&] { comanip::apply_toml_file(c, path); }), "malformed TOML");
}

TEST(ConfigOneLine, ControlCharactersInKeysAndValuesAreEscaped) {
  Config c = comanip::scenario("fig8");
  expect_one_line(message_of([&] { comanip::apply_toml_string(c, "[motion.v_o]\nkind = \"step\\nx\"\n"); }),
                  "got 'step\\nx'");
  expect_one_line(message_of([&] { comanip::apply_toml_string(c, "\"pl\\tant\" = 1\n"); }), "pl\\tant");
  expect_one_line(message_of([&] { comanip::apply_assignment(c, "plant.d=1\n2"); }), "got '1\\n2'");
  expect_one_line(message_of([&] { comanip::apply_assignment(c, "plant.d\x01=1"); }), "plant.d\\x01");
}

}  // namespace
