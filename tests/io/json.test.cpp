// The JSON DOM: round trips, exact numbers, escapes, every syntax error with its line and
// column, truncated and mutated inputs, path-naming getter errors, files (refusals, atomic
// writes), and python's json module as an independent peer for the writer's output.
#include <morphage/io/json.hpp>

#include <catch2/catch.hpp>

#include <cfloat>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

using morphage::InvalidArgument;
using morphage::IOError;
using morphage::JsonValue;
using morphage::ParseError;
using morphage::parseJson;
using morphage::toJson;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

std::string tmpDir() {
#ifdef MORPHAGE_TEST_TMP_DIR
  return MORPHAGE_TEST_TMP_DIR;
#else
  return fs::temp_directory_path().string();
#endif
}

/// A path in the scratch folder, unique to this process.
std::string tmpFile(const std::string& name) {
  return tmpDir() + "/json_test_" + std::to_string(::getpid()) + "_" + name;
}

std::string readAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void writeAll(const std::string& path, const std::string& s) {
  std::ofstream out(path, std::ios::binary);
  out << s;
}

/// Files in the scratch folder whose name starts with `prefix` (to spot leftover temporaries).
std::vector<std::string> filesStartingWith(const std::string& prefix) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(tmpDir())) {
    const std::string n = e.path().filename().string();
    if (n.rfind(prefix, 0) == 0) names.push_back(n);
  }
  return names;
}

/// Parsing `text` must throw ParseError at `line` and `column` with `fragment` in the message.
void expectSyntaxError(const std::string& text, std::int64_t line, int column, const std::string& fragment) {
  INFO("input: " << text.substr(0, 80));
  bool threw = false;
  try {
    parseJson(text, "doc.json");
  } catch (const ParseError& e) {
    threw = true;
    const std::string msg = e.what();
    INFO("message: " << msg);
    CHECK(e.file() == "doc.json");
    CHECK(e.line() == line);
    CHECK_THAT(msg, Contains("doc.json:" + std::to_string(line) + ": column " + std::to_string(column) + ": "));
    CHECK_THAT(msg, Contains(fragment));
  }
  CHECK(threw);
}

/// The message of the InvalidArgument thrown by f (fails when none is thrown).
template <class F>
std::string invalidArgumentMessage(F f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  FAIL("no InvalidArgument thrown");
  return "";
}

const char* const kNestedDoc = R"({
  "name": "scan \"A\" \u00e9\ud83d\ude00",
  "faces": [
    {"age": 31, "weights": [0.1, -2.5e-7, 1e300, 0, -0], "ok": true},
    {"age": 9007199254740993, "tags": [], "meta": {}, "none": null, "off": false}
  ],
  "camera": {"K": [[500, 0, 320], [0, 500.5, 240], [0, 0, 1]], "label with space": "x"},
  "empty": ""
})";

}  // namespace

TEST_CASE("json: a nested document round-trips through toJson in every layout", "[json]") {
  const JsonValue doc = parseJson(kNestedDoc);
  for (int indent : {-1, 0, 2, 4}) {
    INFO("indent " << indent);
    const std::string text = toJson(doc, indent);
    const JsonValue again = parseJson(text);
    CHECK(again == doc);
    CHECK(toJson(again, indent) == text);  // stable
    if (indent < 0) CHECK(text.find('\n') == std::string::npos);
  }
  // Member order is kept exactly.
  const auto& members = doc.asObject();
  REQUIRE(members.size() == 4);
  CHECK(members[0].first == "name");
  CHECK(members[1].first == "faces");
  CHECK(members[2].first == "camera");
  CHECK(members[3].first == "empty");
  CHECK(toJson(parseJson(R"({"b":1,"a":[1,{"c":null}]})"), -1) == R"({"b":1,"a":[1,{"c":null}]})");
  CHECK(toJson(parseJson(R"({"b":1,"a":[]})"), 2) == "{\n  \"b\": 1,\n  \"a\": []\n}");
}

TEST_CASE("json: integers are exact and doubles are shortest round-trip", "[json]") {
  const JsonValue big = parseJson("9007199254740993");
  CHECK(big.isInteger());
  CHECK(big.asInt64() == 9007199254740993LL);
  CHECK(toJson(big) == "9007199254740993");
  CHECK(parseJson("-9223372036854775808").asInt64() == std::numeric_limits<std::int64_t>::min());
  CHECK(parseJson("9223372036854775807").asInt64() == std::numeric_limits<std::int64_t>::max());
  // One past int64: a double, and not an exact integer any more.
  const JsonValue past = parseJson("9223372036854775808");
  CHECK_FALSE(past.isInteger());
  CHECK(past.asDouble() == 9223372036854775808.0);
  CHECK_THROWS_AS(past.asInt64(), InvalidArgument);
  CHECK(parseJson("1e2").asInt64() == 100);  // an integral double is accepted
  CHECK(parseJson("3.0").asInt() == 3);

  CHECK(toJson(JsonValue(0.1)) == "0.1");
  CHECK(parseJson("0.1").asDouble() == 0.1);
  CHECK(toJson(JsonValue(1e-300)) == "1e-300");
  CHECK(toJson(JsonValue(-0.0)) == "-0");
  const JsonValue negZero = parseJson(toJson(JsonValue(-0.0)));
  CHECK(std::signbit(negZero.asDouble()));
  CHECK(toJson(negZero) == "-0");
  CHECK(toJson(JsonValue(3.0)) == "3");
  CHECK(toJson(JsonValue(1.0 / 3.0)) == "0.3333333333333333");
  CHECK(parseJson(toJson(JsonValue(1.0 / 3.0))).asDouble() == 1.0 / 3.0);
  CHECK(parseJson("1.7976931348623157e308").asDouble() == DBL_MAX);
  CHECK(parseJson(toJson(JsonValue(DBL_MAX))).asDouble() == DBL_MAX);
  CHECK(parseJson("5e-324").asDouble() == std::numeric_limits<double>::denorm_min());
  CHECK(parseJson("-1E+2").asDouble() == -100.0);
  // Underflow to zero is fine (and keeps its sign).
  CHECK(parseJson("1e-400").asDouble() == 0.0);
  CHECK(std::signbit(parseJson("-1e-400").asDouble()));
  CHECK(parseJson("0.000e99999").asDouble() == 0.0);
  CHECK(parseJson("0.00001e-99999999999999999999").asDouble() == 0.0);
  CHECK(parseJson("0.0000000000000000000000000000000000000000001e350").asDouble() == 1e307);

  // Random bit patterns (every exponent, subnormals, integral values above 2^53) come back
  // bit for bit, and every written form is read back as a double, never as another integer.
  std::mt19937_64 rng(7);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t bits = rng();
    double d;
    std::memcpy(&d, &bits, sizeof d);
    if (!std::isfinite(d)) continue;
    const std::string text = toJson(JsonValue(d));
    const double back = parseJson(text).asDouble();
    std::uint64_t backBits;
    std::memcpy(&backBits, &back, sizeof back);
    if (backBits != bits) FAIL("double " << text << " did not round-trip");
    if (parseJson(text) != JsonValue(d)) FAIL("double " << text << " reads back as another value");
    ++checked;
  }
  CHECK(checked > 19000);
}

TEST_CASE("json: escapes decode to the expected UTF-8 and encode back", "[json]") {
  const JsonValue s = parseJson(R"("\"\\\/\b\f\n\r\t\u0041\u00e9\u20AC\ud83d\ude00\u0000x")");
  const std::string expected = std::string("\"\\/\b\f\n\r\tA\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80") + '\0' + "x";
  CHECK(s.asString() == expected);
  CHECK(toJson(s) == "\"\\\"\\\\/\\b\\f\\n\\r\\t" "A\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80\\u0000x\"");
  // Raw UTF-8 passes through unchanged.
  CHECK(parseJson("\"\xC3\xA9\xF0\x9F\x98\x80\"").asString() == "\xC3\xA9\xF0\x9F\x98\x80");
  // Every ASCII character survives a round trip, control characters as \u00XX.
  std::string all;
  for (int c = 0; c < 128; ++c) all += char(c);
  const std::string text = toJson(JsonValue(all));
  CHECK_THAT(text, Contains("\\u001f"));
  CHECK(parseJson(text).asString() == all);
  CHECK(parseJson(R"("\uD834\uDD1E")").asString() == "\xF0\x9D\x84\x9E");  // U+1D11E, upper-case hex
}

TEST_CASE("json: syntax errors name the line and column", "[json]") {
  // Missing comma, reported where the next member starts: line 3, column 5.
  expectSyntaxError("{\n  \"b\": 1\n    \"c\": 2\n}", 3, 5, "expected ',' or '}' after object member");
  expectSyntaxError("{\n  \"a\": {\n    \"b\": 1\n    \"c\": 2\n  }\n}", 4, 5, "expected ',' or '}' after object member");
  expectSyntaxError("[\n  1,\n  2 3]", 3, 5, "expected ',' or ']' after array element");
  expectSyntaxError("{\"a\": 1,\n \"b\": 2,\n}", 3, 1, "trailing commas are not allowed");
  expectSyntaxError("[1, 2, ]", 1, 8, "trailing commas are not allowed");
  expectSyntaxError("{\"k\": 1,\n  \"k\": 2}", 2, 3, "duplicate member name \"k\"");
  expectSyntaxError("{\"a\" 1}", 1, 6, "expected ':'");
  expectSyntaxError("{1: 2}", 1, 2, "member name in double quotes");
  expectSyntaxError("{'a': 2}", 1, 2, "member name in double quotes");
  expectSyntaxError("[01]", 1, 2, "leading zeros");
  expectSyntaxError("-012", 1, 1, "leading zeros");
  expectSyntaxError("[1.]", 1, 4, "expected a digit after '.'");
  expectSyntaxError("1e", 1, 3, "expected a digit in the exponent");
  expectSyntaxError("-", 1, 2, "expected a digit after '-'");
  expectSyntaxError("[.5]", 1, 2, "unexpected character '.'");
  expectSyntaxError("+1", 1, 1, "unexpected character '+'");
  expectSyntaxError("\n  [1e999]", 2, 4, "number out of range");
  expectSyntaxError("-1e999", 1, 1, "number out of range");
  expectSyntaxError("1.7976931348623159e308", 1, 1, "number out of range");
  expectSyntaxError("[NaN]", 1, 2, "NaN and Infinity are not valid JSON");
  expectSyntaxError("-Infinity", 1, 2, "NaN and Infinity");
  expectSyntaxError("[\"\\ud83d\"]", 1, 3, "lone high surrogate");
  expectSyntaxError("\"ab\\ude00\"", 1, 4, "lone low surrogate");
  expectSyntaxError("\"\\ud83d\\u0041\"", 1, 2, "not followed by a low surrogate");
  expectSyntaxError("\"\\u12g4\"", 1, 2, "four hex digits");
  expectSyntaxError("\"\\x\"", 1, 2, "invalid escape '\\x'");
  expectSyntaxError("{\"a\":\n \"x\ty\"}", 2, 4, "control character 0x09");
  expectSyntaxError("\"line\nbreak\"", 1, 6, "control character 0x0A");
  expectSyntaxError("\"\xC3\xA9\xFF\"", 1, 3, "invalid UTF-8");  // column counts characters
  expectSyntaxError("\"\xC0\xAF\"", 1, 2, "invalid UTF-8");      // overlong '/'
  expectSyntaxError("\"\xED\xA0\x80\"", 1, 2, "invalid UTF-8");  // encoded surrogate
  expectSyntaxError("{} x", 1, 4, "unexpected character 'x' after the JSON value");
  expectSyntaxError("1 2", 1, 3, "after the JSON value");
  expectSyntaxError("nulll", 1, 5, "after the JSON value");
  expectSyntaxError("[tru]", 1, 2, "invalid literal, expected 'true'");
  expectSyntaxError("", 1, 1, "empty input");
  expectSyntaxError(" \n\t ", 2, 3, "empty input");
  expectSyntaxError("// comment\n{}", 1, 1, "unexpected character '/'");
  expectSyntaxError("[1 /* c */]", 1, 4, "expected ',' or ']'");
  expectSyntaxError("\"abc", 1, 5, "unexpected end of input in string");
  expectSyntaxError("[\x01]", 1, 2, "unexpected byte 0x01");
  // Depth: 512 levels parse, 513 do not (and the message says why).
  CHECK_NOTHROW(parseJson(std::string(512, '[') + std::string(512, ']')));
  expectSyntaxError(std::string(513, '[') + std::string(513, ']'), 1, 513, "nesting deeper than 512 levels");
  expectSyntaxError(std::string(300, '[') + "{\"a\":" + std::string(300, '['), 1, 517, "nesting deeper than 512");
  // A byte order mark is skipped and does not shift columns.
  CHECK(parseJson("\xEF\xBB\xBF[1]") == parseJson("[1]"));
  expectSyntaxError("\xEF\xBB\xBF[1,]", 1, 4, "trailing commas");
}

TEST_CASE("json: duplicate keys are found in large objects too", "[json]") {
  std::string text = "{";
  for (int i = 0; i < 100; ++i) text += "\"k" + std::to_string(i) + "\": " + std::to_string(i) + ",";
  CHECK(parseJson(text + "\"last\": 0}").size() == 101);
  expectSyntaxError(text + "\"k42\": 0}", 1, int(text.size()) + 1, "duplicate member name \"k42\"");
}

TEST_CASE("json: every prefix of a valid document throws ParseError, never anything else", "[json]") {
  const std::string doc = toJson(parseJson(kNestedDoc), -1);
  const std::string pretty = kNestedDoc;
  for (const std::string& d : {doc, pretty}) {
    REQUIRE_NOTHROW(parseJson(d));
    for (std::size_t n = 0; n < d.size(); ++n) {
      INFO("prefix length " << n);
      CHECK_THROWS_AS(parseJson(d.substr(0, n)), ParseError);
    }
  }
}

TEST_CASE("json: mutated documents either parse and round-trip or throw ParseError", "[json]") {
  const std::string base = kNestedDoc;
  std::mt19937 rng(12345);  // raw engine output only: identical on every standard library
  const char interesting[] = "{}[],:\"\\u0e-+.1 \n\xC3\xA9\xFF";
  int parsed = 0;
  for (int iter = 0; iter < 4000; ++iter) {
    std::string d = base;
    const int edits = 1 + int(rng() % 3);
    for (int k = 0; k < edits && !d.empty(); ++k) {
      const std::size_t at = rng() % d.size();
      const char c = (rng() % 2) ? interesting[rng() % (sizeof interesting - 1)] : char(rng() % 256);
      switch (rng() % 3) {
        case 0: d[at] = c; break;
        case 1: d.insert(d.begin() + std::ptrdiff_t(at), c); break;
        default: d.erase(at, 1);
      }
    }
    try {
      const JsonValue v = parseJson(d);
      ++parsed;
      CHECK(parseJson(toJson(v)) == v);
    } catch (const ParseError&) {
    }
  }
  CHECK(parsed > 0);
}

TEST_CASE("json: getter errors name the source, line and path", "[json]") {
  const std::string text = "{\n  \"faces\": [\n    {\"age\": 30},\n    {\"age\": \"old\", \"t\": [1, 2], \"n\": 1.5,\n"
                           "     \"big\": 1e300, \"i\": 3000000000, \"odd key\": [1, \"x\"]}\n  ]\n}";
  const JsonValue doc = parseJson(text, "faces.json");
  const JsonValue& face = doc.at("faces").at(1);
  CHECK(face.path() == "faces[1]");
  CHECK(face.line() == 4);
  CHECK(face.sourceName() == "faces.json");
  CHECK(face.at("odd key").at(1).path() == "faces[1][\"odd key\"][1]");

  CHECK(invalidArgumentMessage([&] { (void)face.at("age").asDouble(); }) ==
        "faces.json:4: faces[1].age: expected a number, got string");
  CHECK_THAT(invalidArgumentMessage([&] { (void)face.getDouble("age", 1.0); }), Contains("faces[1].age: expected a number"));
  CHECK_THAT(invalidArgumentMessage([&] { (void)face.at("missing"); }),
             Contains("faces.json:4: faces[1]: missing required member \"missing\""));
  CHECK_THAT(invalidArgumentMessage([&] { (void)doc.at("faces").at(5); }),
             Contains("faces.json:2: faces: index 5 out of range (array has 2 elements)"));
  CHECK_THAT(invalidArgumentMessage([&] { (void)face.at("t").asDoubles(3); }), Contains("faces[1].t: expected 3 numbers, got 2"));
  CHECK_THAT(invalidArgumentMessage([&] { (void)face.at("odd key").asDoubles(); }),
             Contains("faces.json:5: faces[1][\"odd key\"][1]: expected a number, got string"));
  CHECK_THAT(invalidArgumentMessage([&] { (void)face.at("n").asInt64(); }), Contains("faces[1].n: expected an integer, got 1.5"));
  CHECK_THAT(invalidArgumentMessage([&] { (void)face.at("big").asInt64(); }), Contains("int64 range, got 1e+300"));
  CHECK_THAT(invalidArgumentMessage([&] { (void)face.at("i").asInt(); }), Contains("faces[1].i: expected an integer in the int range"));
  CHECK(face.at("i").asInt64() == 3000000000LL);
  CHECK_THAT(invalidArgumentMessage([&] { (void)face.at("t").asString(); }), Contains("expected a string, got array"));
  CHECK_THAT(invalidArgumentMessage([&] { (void)face.at("t").find("x"); }), Contains("faces[1].t: expected an object, got array"));
  CHECK_THAT(invalidArgumentMessage([&] { (void)doc.asArray(); }), Contains("faces.json:1: (root): expected an array, got object"));
  CHECK_THAT(invalidArgumentMessage([&] { throw face.at("n").error("must be an integer"); }),
             Contains("faces.json:4: faces[1].n: must be an integer"));

  // Optional members: default when absent, value when present.
  CHECK(face.getDouble("absent", 7.5) == 7.5);
  CHECK(face.getDouble("n", 0) == 1.5);
  CHECK(face.getInt("absent", 3) == 3);
  CHECK(face.getString("absent", "d") == "d");
  CHECK(face.getBool("absent", true));
  CHECK_THROWS_AS(face.getBool("n", true), InvalidArgument);
  CHECK(face.at("t").asDoubles(2) == std::vector<double>{1, 2});
  CHECK(face.at("t").asInts() == std::vector<int>{1, 2});
  CHECK(face.find("absent") == nullptr);
  CHECK(face.contains("t"));
}

TEST_CASE("json: values built in code", "[json]") {
  JsonValue doc = JsonValue::object();
  doc["name"] = "scan";
  doc["count"] = std::size_t(3);
  doc.set("scale", 0.5);
  doc.set("count", 4);  // replaces in place
  JsonValue list;       // null becomes an array on push_back
  list.push_back(1);
  list.push_back(true);
  list.push_back(nullptr);
  list.push_back(std::string("s"));
  list.push_back(JsonValue::object());
  doc.set("list", list);
  doc["nested"]["deep"] = std::int64_t(-5);  // null member becomes an object
  CHECK(toJson(doc, -1) == R"({"name":"scan","count":4,"scale":0.5,"list":[1,true,null,"s",{}],"nested":{"deep":-5}})");
  CHECK(doc.size() == 5);
  CHECK(doc.at("list").size() == 5);
  CHECK(doc["list"][1].asBool());
  CHECK(doc.path().empty());
  CHECK(doc.line() == -1);
  CHECK(doc.at("count").path().empty());

  CHECK_THROWS_AS(JsonValue(std::nan("")), InvalidArgument);
  CHECK_THROWS_AS(JsonValue(std::numeric_limits<double>::infinity()), InvalidArgument);
  CHECK_THROWS_AS(JsonValue(std::numeric_limits<std::uint64_t>::max()), InvalidArgument);
  CHECK(JsonValue(std::uint64_t(9223372036854775807ULL)).asInt64() == 9223372036854775807LL);
  CHECK_THROWS_AS(JsonValue(static_cast<const char*>(nullptr)), InvalidArgument);
  CHECK_THROWS_AS(JsonValue(1).push_back(2), InvalidArgument);
  CHECK_THROWS_AS(JsonValue::array()["k"], InvalidArgument);
  CHECK_THAT(invalidArgumentMessage([&] { (void)JsonValue(1).asString(); }), Contains("(root): expected a string, got number"));

  // Equality: member order does not matter, 1 == 1.0, exact int64 vs double.
  CHECK(parseJson(R"({"a":1,"b":[2.0]})") == parseJson(R"({"b":[2],"a":1.0})"));
  CHECK(parseJson(R"({"a":1})") != parseJson(R"({"a":1,"b":2})"));
  CHECK(parseJson("9007199254740993") != JsonValue(9007199254740992.0));
  CHECK(parseJson("9007199254740992") == JsonValue(9007199254740992.0));
  // Integral doubles above 2^53 are written with their exact digits, so they read back equal.
  CHECK(toJson(JsonValue(1234567890123456800.0)) == "1234567890123456768");
  CHECK(parseJson(toJson(JsonValue(1234567890123456800.0))) == JsonValue(1234567890123456800.0));
  CHECK(parseJson("1234567890123456800") != JsonValue(1234567890123456800.0));  // exact int differs
  CHECK(toJson(JsonValue(1e300)) == "1e+300");
  CHECK(JsonValue("1") != JsonValue(1));
}

TEST_CASE("json: the writer refuses values no reader would accept", "[json]") {
  JsonValue doc = JsonValue::object();
  doc["items"].push_back(JsonValue("fine"));
  doc["items"].push_back(JsonValue(std::string("bad\xFF")));
  CHECK_THAT(invalidArgumentMessage([&] { (void)toJson(doc); }), Contains("toJson: items[1]: string is not valid UTF-8"));
  JsonValue deep = 1;
  for (int i = 0; i < 513; ++i) {
    JsonValue a = JsonValue::array();
    a.push_back(std::move(deep));
    deep = std::move(a);
  }
  CHECK_THAT(invalidArgumentMessage([&] { (void)toJson(deep); }), Contains("nesting deeper than 512"));
  CHECK_NOTHROW(toJson(deep.at(0)));
  CHECK_THROWS_AS(toJson(doc, 100), InvalidArgument);
}

TEST_CASE("json: readJsonFile refuses what is not a regular JSON file", "[json]") {
  CHECK_THROWS_AS(morphage::readJsonFile(tmpDir()), IOError);
  const std::string missing = tmpFile("missing.json");
  CHECK_THAT(std::string([&] {
               try {
                 morphage::readJsonFile(missing);
               } catch (const IOError& e) {
                 return std::string(e.what());
               }
               return std::string("no IOError");
             }()),
             Contains(missing));
  if (fs::exists("/dev/zero")) CHECK_THROWS_AS(morphage::readJsonFile("/dev/zero"), IOError);
  const std::string fifo = tmpFile("fifo.json");
  std::remove(fifo.c_str());
  if (::mkfifo(fifo.c_str(), 0600) == 0) {
    CHECK_THROWS_AS(morphage::readJsonFile(fifo), IOError);  // must not block opening it
    std::remove(fifo.c_str());
  }
  // A syntax error in a file names the file.
  const std::string bad = tmpFile("bad.json");
  writeAll(bad, "{\n  \"a\": [1,,2]\n}\n");
  try {
    morphage::readJsonFile(bad);
    FAIL("no ParseError");
  } catch (const ParseError& e) {
    CHECK(e.file() == bad);
    CHECK(e.line() == 2);
    CHECK_THAT(std::string(e.what()), Contains(bad + ":2: column 11: unexpected character ','"));
  }
  std::remove(bad.c_str());
}

TEST_CASE("json: writeJsonFile writes atomically and leaves no temporaries", "[json]") {
  const std::string prefix = "json_test_" + std::to_string(::getpid()) + "_out";
  const std::string path = tmpFile("out.json");
  const JsonValue doc = parseJson(kNestedDoc);
  morphage::writeJsonFile(path, doc);
  CHECK(readAll(path) == toJson(doc) + "\n");
  CHECK(morphage::readJsonFile(path) == doc);
  CHECK(morphage::readJsonFile(path).at("faces").at(1).sourceName() == path);
  CHECK(filesStartingWith(prefix) == std::vector<std::string>{"json_test_" + std::to_string(::getpid()) + "_out.json"});

  // A value that cannot be serialised leaves the target as it was.
  JsonValue bad = JsonValue::object();
  bad["s"] = std::string("\xC3");
  CHECK_THROWS_AS(morphage::writeJsonFile(path, bad), InvalidArgument);
  CHECK(readAll(path) == toJson(doc) + "\n");
  CHECK(filesStartingWith(prefix).size() == 1);

  morphage::writeJsonFile(path, doc, -1);
  CHECK(readAll(path) == toJson(doc, -1) + "\n");
  CHECK_THROWS_AS(morphage::writeJsonFile(tmpFile("no_such_dir/x.json"), doc), IOError);
  std::remove(path.c_str());
}

TEST_CASE("json: python's json module reads every toJson output with equal values", "[json][peer]") {
  const std::string python = "/usr/bin/python3";
  if (!fs::exists(python)) {
    const char* req = std::getenv("MORPHAGE_REQUIRE_PEERS");
    if (req && *req && std::string(req) != "0") FAIL("required peer missing: " << python);
    WARN("peer " << python << " not available; comparison skipped");
    return;
  }
  // Many numbers: random bit patterns (all exponents, subnormals), decimals, integer edges.
  std::mt19937_64 rng(2024);
  JsonValue numbers = JsonValue::array();
  for (int i = 0; i < 3000; ++i) {
    const std::uint64_t bits = rng();
    double d;
    std::memcpy(&d, &bits, sizeof d);
    if (std::isfinite(d)) numbers.push_back(d);
    numbers.push_back(double(std::int64_t(rng() % 2000001) - 1000000) / 1000.0);
    numbers.push_back(std::int64_t(rng()));
  }
  for (double d : {0.1, 1e-300, -0.0, 5e-324, DBL_MAX, -DBL_MAX, DBL_MIN, 1e21, 1e22, 123456789.125, 9007199254740993.0})
    numbers.push_back(d);
  for (std::int64_t i : {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max(),
                         std::int64_t(9007199254740993), std::int64_t(0), std::int64_t(-1)})
    numbers.push_back(i);
  JsonValue doc = parseJson(kNestedDoc);
  doc["numbers"] = numbers;
  std::string ctrl;
  for (int c = 1; c < 0x20; ++c) ctrl += char(c);
  doc["control"] = ctrl + "\x7F\"\\/";
  doc["astral"] = "\xF0\x9F\x98\x80\xF4\x8F\xBF\xBF";

  const std::string script = tmpFile("peer.py");
  writeAll(script,
           "import json, sys\n"
           "def bad(c):\n"
           "    raise SystemExit('non-standard constant ' + c)\n"
           "args = sys.argv[1:]\n"
           "for src, dst in zip(args[0::2], args[1::2]):\n"
           "    with open(src, 'rb') as f:\n"
           "        v = json.loads(f.read().decode('utf-8'), parse_constant=bad)\n"
           "    with open(dst, 'w') as f:\n"
           "        json.dump(v, f)\n");
  auto quoted = [](const std::string& p) { return "'" + p + "'"; };  // scratch paths have no quotes
  std::string cmd = python + " " + quoted(script);
  std::vector<std::string> ins, outs;
  for (int indent : {-1, 0, 2}) {
    const std::string in = tmpFile("peer_in" + std::to_string(indent + 1) + ".json");
    const std::string out = tmpFile("peer_out" + std::to_string(indent + 1) + ".json");
    morphage::writeJsonFile(in, doc, indent);
    cmd += " " + quoted(in) + " " + quoted(out);
    ins.push_back(in);
    outs.push_back(out);
  }
  REQUIRE(std::system(cmd.c_str()) == 0);
  for (const std::string& out : outs) {
    INFO("python output " << out);
    const JsonValue back = morphage::readJsonFile(out);
    CHECK(back == doc);
    // Bit-exact doubles (== alone would accept 0 for -0; python reads "-0" as the integer 0).
    const auto& a = back.at("numbers").asArray();
    const auto& b = doc.at("numbers").asArray();
    REQUIRE(a.size() == b.size());
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (b[i].isInteger() ? a[i].asInt64() != b[i].asInt64()
                           : (a[i].asDouble() != b[i].asDouble() && b[i].asDouble() != 0.0))
        ++mismatches;
    CHECK(mismatches == 0);
    std::remove(out.c_str());
  }
  for (const std::string& in : ins) std::remove(in.c_str());
  std::remove(script.c_str());
}
