#include "trackpick/common/config.hpp"

#include <gtest/gtest.h>

using trackpick::ConfigError;
using trackpick::ConfigNode;

TEST(Config, ReadsTypedValuesWithRanges) {
  auto c =
      ConfigNode::load_string("belt:\n  speed_mps: 0.25\n  parts: 3\n  name: main\n", "cell.yaml");
  EXPECT_DOUBLE_EQ(c.at("belt").get_double("speed_mps", 0.0, 0.5), 0.25);
  EXPECT_EQ(c.at("belt").get_int("parts", 1, 10), 3);
  EXPECT_EQ(c.at("belt").get_string("name"), "main");
  EXPECT_DOUBLE_EQ(c.at("belt").get_double("missing", 0, 1, 0.5), 0.5);
}

TEST(Config, ErrorsNameFileKeyAndRange) {
  auto c = ConfigNode::load_string("belt:\n  speed_mps: 0.9\n", "cell.yaml");
  try {
    c.at("belt").get_double("speed_mps", 0.0, 0.5);
    FAIL();
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cell.yaml"), std::string::npos);
    EXPECT_NE(msg.find("belt.speed_mps"), std::string::npos);
    EXPECT_NE(msg.find("[0, 0.5]"), std::string::npos);
  }
  EXPECT_THROW(c.at("belt").at("length_m"), ConfigError);
}

TEST(Config, RefusesUnknownKeysNaNAndJunk) {
  auto c = ConfigNode::load_string("a: 1\nb: .nan\nc: 3x\n", "x.yaml");
  EXPECT_THROW(c.allow_only({"a", "b"}), ConfigError);
  EXPECT_THROW(c.get_double("b", -1, 1), ConfigError);
  EXPECT_THROW(c.get_double("c", 0, 10), ConfigError);
  EXPECT_THROW(ConfigNode::load_string("a: [1, 2", "bad.yaml"), ConfigError);
  EXPECT_THROW(ConfigNode::load_file("/nonexistent/file.yaml"), ConfigError);
}

TEST(Config, KeysThatAreNotNamesAreRefusedNamingTheFile) {
  // found by the config_yaml fuzz harness: a list, a map or null as a map key escaped from
  // items() and allow_only() as a yaml-cpp conversion error that named no file
  for (const char* text : {"a: 1\n[1, 2]: x\n", "{b: 2}: x\n", "~: 1\n"}) {
    const auto c = ConfigNode::load_string(text, "keys.yaml");
    for (int which = 0; which < 2; ++which) {
      try {
        if (which == 0)
          (void)c.items();
        else
          c.allow_only({"a"});
        FAIL() << text;
      } catch (const ConfigError& e) {
        EXPECT_EQ(e.file(), "keys.yaml");
        EXPECT_NE(std::string(e.what()).find("map key"), std::string::npos) << e.what();
      }
    }
  }
}

TEST(Config, ListsAndChoices) {
  auto c = ConfigNode::load_string("q: [1, 2, 3]\nmode: pinch\n", "x.yaml");
  EXPECT_EQ(c.at("q").as_doubles(3).size(), 3u);
  EXPECT_THROW(c.at("q").as_doubles(7), ConfigError);
  EXPECT_EQ(c.at("mode").as_choice({"basic", "pinch"}), "pinch");
  EXPECT_THROW(c.at("mode").as_choice({"basic", "wide"}), ConfigError);
}
