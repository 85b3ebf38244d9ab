#include "formats/label_names.h"

#include <doctest/doctest.h>

#include "lib/core/error.h"
#include "tests/test_support.h"

using isotet::formats::parse_label_names;

TEST_CASE("label_names: '5 liver', '5,liver', quoted, ITK-SNAP and Slicer lines, comments and blanks") {
  const std::string text =
      "# a comment\n"
      "\n"
      "5 liver\n"
      "6,spleen\n"
      "7\tleft kidney  \n"
      "  8 \"gall bladder\"\r\n"
      "################################################\n"
      "    0     0    0    0        0  0  0    \"Clear Label\"\n"
      "    9   255    0    0        1  1  1    \"aorta\"\n"
      "10 stomach 128 174 128 255\n"
      "11 L1 vertebra\n";
  const auto names = parse_label_names(text, "labels.txt");
  const std::map<int, std::string> expected = {{0, "Clear Label"}, {5, "liver"},     {6, "spleen"},  {7, "left kidney"},
                                               {8, "gall bladder"}, {9, "aorta"},     {10, "stomach"}, {11, "L1 vertebra"}};
  CHECK(names == expected);
  CHECK(parse_label_names("5 liver\n5 liver\n", "t").size() == 1);  // the same name twice is fine
  CHECK(parse_label_names("", "t").empty());
}

TEST_CASE("label_names: a bad line is a FormatError naming the file and the line") {
  auto message = [](const std::string& text) {
    return isotet::test::first_message([&] { parse_label_names(text, "labels.txt"); });
  };
  CHECK(message("5 liver\nliver 5\n").rfind("labels.txt:2: the label of 'liver 5' is not an integer", 0) == 0);
  CHECK(message("# x\n5\n").rfind("labels.txt:2: no name after the label", 0) == 0);
  CHECK(message("5 \"liver\n").rfind("labels.txt:1: unclosed quote", 0) == 0);
  CHECK(message("5 \"\"\n").rfind("labels.txt:1: an empty name", 0) == 0);
  CHECK(message("1 a\n2 b\n1 c\n").rfind("labels.txt:3: label 1 is named twice ('a' and 'c')", 0) == 0);
  CHECK(message("99999999999 big\n").rfind("labels.txt:1: label 99999999999 is out of range", 0) == 0);
  CHECK_THROWS_AS(parse_label_names("x\n", "t"), isotet::FormatError);
}
