// Shared check for the corrupt-file tests: parsing must throw ParseError whose position (line
// for text formats, byte offset for binary ones) is the expected one and is part of the message.
#pragma once

#include <catch2/catch.hpp>

#include <morphage/core/error.hpp>

#include <cstdint>
#include <string>

namespace morphage_test {

/// A corrupt input and where its error must point: `line` (text, 1-based) and/or `byte`; -1
/// accepts any position (the message must still carry one).
struct CorruptCase {
  const char* what;
  std::string data;
  std::int64_t line;
  std::int64_t byte;
};

/// `binary`: the error must give a byte offset (binary formats have no lines).
template <class Parse>
void expectParseError(const CorruptCase& c, Parse parse, bool binary = false) {
  INFO("case: " << c.what);
  bool threw = false;
  try {
    parse(c.data);
  } catch (const morphage::ParseError& e) {
    threw = true;
    const std::string msg = e.what();
    INFO("message: " << msg);
    if (binary) REQUIRE(e.byteOffset() >= 0);
    CHECK((e.line() >= 1 || e.byteOffset() >= 0));
    if (e.line() >= 1) CHECK(msg.find(e.file() + ":" + std::to_string(e.line()) + ":") != std::string::npos);
    if (e.byteOffset() >= 0) CHECK(msg.find("byte " + std::to_string(e.byteOffset()) + ":") != std::string::npos);
    if (c.line >= 0) CHECK(e.line() == c.line);
    if (c.byte >= 0) CHECK(e.byteOffset() == c.byte);
  }
  CHECK(threw);
}

}  // namespace morphage_test
