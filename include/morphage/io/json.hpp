/// \file json.hpp
/// A small, dependency-free JSON DOM (RFC 8259) for the library's metadata files: cameras,
/// render scenes, wrinkle model metadata, labeled curves and model.json.
///
/// Parsing is strict: no comments, trailing commas, leading zeros, NaN or Infinity; strings must
/// be valid UTF-8; nesting is limited to 512 levels. Syntax errors throw ParseError with the file,
/// the line and (in the message) the column. Every parsed value remembers its source, line and
/// JSON path, so type and lookup errors raised later from the getters still say where, as
/// InvalidArgument: `cameras.json:12: cameras[2].fx: expected a number, got string`.
/// Objects keep insertion order and the writer is deterministic (shortest round-trip doubles),
/// so written files diff cleanly.
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <ostream>
#include <initializer_list>
#include <string>
#include <system_error>
#include <type_traits>
#include <unordered_set>
#include <utility>
#include <vector>

#include "morphage/core/atomic_file.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/number_text.hpp"

namespace morphage {

namespace detail {
/// Nesting limit of both parser and writer: deeper than any real file, shallow enough that the
/// recursive descent cannot exhaust the stack (and everything written can be read back).
constexpr int jsonMaxDepth = 512;
/// readJsonFile refuses larger files rather than trying to hold them.
constexpr std::uintmax_t jsonMaxFileSize = std::uintmax_t(1) << 30;

/// Length of the well-formed UTF-8 sequence at p (n bytes available), or 0 when it is malformed:
/// truncated, overlong, an encoded surrogate or above U+10FFFF.
inline std::size_t jsonUtf8Length(const unsigned char* p, std::size_t n) {
  const unsigned c = p[0];
  if (c < 0x80) return 1;
  const std::size_t len = (c >= 0xC2 && c <= 0xDF) ? 2 : (c >= 0xE0 && c <= 0xEF) ? 3 : (c >= 0xF0 && c <= 0xF4) ? 4 : 0;
  if (len == 0 || n < len) return 0;
  // The second byte's range excludes overlong forms (E0, F0), surrogates (ED), > U+10FFFF (F4).
  const unsigned lo = c == 0xE0 ? 0xA0 : c == 0xF0 ? 0x90 : 0x80;
  const unsigned hi = c == 0xED ? 0x9F : c == 0xF4 ? 0x8F : 0xBF;
  if (p[1] < lo || p[1] > hi) return 0;
  for (std::size_t i = 2; i < len; ++i)
    if (p[i] < 0x80 || p[i] > 0xBF) return 0;
  return len;
}

inline void jsonAppendUtf8(std::string& out, std::uint32_t cp) {
  static const unsigned lead[] = {0x00, 0xC0, 0xE0, 0xF0};
  const int extra = cp < 0x80 ? 0 : cp < 0x800 ? 1 : cp < 0x10000 ? 2 : 3;  // continuation bytes
  out += char(lead[extra] | (cp >> (6 * extra)));
  for (int k = extra - 1; k >= 0; --k) out += char(0x80 | ((cp >> (6 * k)) & 0x3F));
}

/// Appends s as a JSON string literal. Control characters are escaped; everything else,
/// including UTF-8, is copied as it is.
inline void jsonAppendQuoted(std::string& out, const std::string& s) {
  static const char hex[] = "0123456789abcdef";
  out += '"';
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c >= 0x20) {
      out += ch;
    } else if (c >= '\b' && c <= '\r' && c != '\v') {
      out += '\\';
      out += "btn?fr"[c - '\b'];  // \b \t \n (\v has no short form) \f \r
    } else {
      out += "\\u00";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  out += '"';
}

/// Appends a member to a JSON path: `.key`, or `["key"]` when the key is not identifier-like.
inline void jsonAppendKey(std::string& path, const std::string& key) {
  bool ident = !key.empty() && !(key[0] >= '0' && key[0] <= '9');
  for (const char c : key)
    ident = ident && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_');
  if (ident) {
    path += (path.empty() ? "" : ".") + key;
  } else {
    path += '[';
    jsonAppendQuoted(path, key);
    path += ']';
  }
}

inline void jsonAppendIndex(std::string& path, std::size_t index) { path += "[" + std::to_string(index) + "]"; }

/// Shortest text that reads back to exactly d (core/number_text.hpp: std::to_chars, locale
/// independent; integral values print exactly, so "1234567890123456768" reads back equal).
inline std::string jsonFormatDouble(double d) {
  std::string s;
  appendShortest(s, d);
  return s;
}

class JsonParser;
}  // namespace detail

/// A JSON value: null, boolean, number, string, array or object (members in insertion order,
/// keys unique). Numbers hold a double and, when they are integers that fit int64 exactly, the
/// exact int64 too. Values parsed from text carry their source name, line and JSON path for
/// error messages; values built in code have an empty source and path "" (the root).
class JsonValue {
public:
  enum class Kind : std::uint8_t { Null, Bool, Number, String, Array, Object };
  using Member = std::pair<std::string, JsonValue>;

  JsonValue() = default;  ///< null
  JsonValue(std::nullptr_t) {}
  /// A boolean (a template so that pointers do not silently convert to bool).
  template <class T, std::enable_if_t<std::is_same_v<T, bool>, int> = 0>
  JsonValue(T b) : kind_(Kind::Bool), bool_(b) {}
  /// An exact integer; unsigned values above INT64_MAX throw InvalidArgument.
  template <class T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool> &&
                                          !std::is_same_v<T, char>, int> = 0>
  JsonValue(T i) : kind_(Kind::Number), isInt_(true) {
    if constexpr (std::is_unsigned_v<T> && sizeof(T) >= sizeof(std::int64_t))
      if (i > static_cast<T>(std::numeric_limits<std::int64_t>::max()))
        throw InvalidArgument("JsonValue: integer " + std::to_string(i) + " does not fit int64");
    int_ = static_cast<std::int64_t>(i);
    number_ = static_cast<double>(int_);
  }
  /// A number; NaN and infinity throw InvalidArgument (JSON cannot represent them).
  JsonValue(double d) : kind_(Kind::Number), number_(d) {
    if (!std::isfinite(d)) throw InvalidArgument("JsonValue: JSON has no NaN or infinity");
  }
  JsonValue(char) = delete;  // a char is neither a number nor a string here: say which
  JsonValue(const char* s) : kind_(Kind::String) {
    if (!s) throw InvalidArgument("JsonValue: null string pointer");
    string_ = s;
  }
  JsonValue(std::string s) : kind_(Kind::String), string_(std::move(s)) {}
  static JsonValue array() { JsonValue v; v.kind_ = Kind::Array; return v; }    ///< []
  static JsonValue object() { JsonValue v; v.kind_ = Kind::Object; return v; }  ///< {}

  Kind kind() const noexcept { return kind_; }
  bool isNull() const noexcept { return kind_ == Kind::Null; }
  bool isBool() const noexcept { return kind_ == Kind::Bool; }
  bool isNumber() const noexcept { return kind_ == Kind::Number; }
  /// A number holding an exact int64: an integer literal in range (not "-0"), or built from one.
  bool isInteger() const noexcept { return kind_ == Kind::Number && isInt_; }
  bool isString() const noexcept { return kind_ == Kind::String; }
  bool isArray() const noexcept { return kind_ == Kind::Array; }
  bool isObject() const noexcept { return kind_ == Kind::Object; }
  /// "null", "boolean", "number", "string", "array" or "object".
  static const char* kindName(Kind k) noexcept {
    static const char* const names[] = {"null", "boolean", "number", "string", "array", "object"};
    return names[static_cast<int>(k)];
  }

  /// JSON path from the document root, e.g. "faces[3].wrinkles[0].age"; "" for the root.
  const std::string& path() const noexcept { return path_; }
  /// Name given to parseJson (the file for readJsonFile); "" for values built in code.
  const std::string& sourceName() const noexcept {
    static const std::string none;
    return source_ ? *source_ : none;
  }
  /// 1-based line where the value starts, or -1 for values built in code.
  std::int64_t line() const noexcept { return line_; }
  /// "source:line: path" (or just the path; "(root)" when empty), the prefix of error messages.
  std::string where() const {
    std::string s;
    if (source_ && !source_->empty()) {
      s = *source_;
      if (line_ >= 0) s += ":" + std::to_string(line_);
      s += ": ";
    }
    return s + (path_.empty() ? std::string("(root)") : path_);
  }
  /// An InvalidArgument saying where this value is, for the caller's own checks:
  /// `throw v.error("focal length must be positive")`.
  InvalidArgument error(const std::string& what) const { return InvalidArgument(where() + ": " + what); }

  /// Typed getters; a value of another kind throws InvalidArgument naming the path.
  bool asBool() const { require(Kind::Bool, "a boolean"); return bool_; }
  double asDouble() const { require(Kind::Number, "a number"); return number_; }
  /// The exact integer; also accepts integral doubles such as 3.0 or 1e2. Fractions, values
  /// outside int64 and non-numbers throw InvalidArgument.
  std::int64_t asInt64() const {
    require(Kind::Number, "an integer");
    if (isInt_) return int_;
    if (number_ != std::trunc(number_))
      throw error("expected an integer, got " + detail::jsonFormatDouble(number_));
    if (!(number_ >= -9223372036854775808.0 && number_ < 9223372036854775808.0))
      throw error("expected an integer in the int64 range, got " + detail::jsonFormatDouble(number_));
    return static_cast<std::int64_t>(number_);
  }
  int asInt() const {
    const std::int64_t v = asInt64();
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      throw error("expected an integer in the int range, got " + std::to_string(v));
    return static_cast<int>(v);
  }
  const std::string& asString() const { require(Kind::String, "a string"); return string_; }
  const std::vector<JsonValue>& asArray() const { require(Kind::Array, "an array"); return array_; }
  const std::vector<Member>& asObject() const { require(Kind::Object, "an object"); return object_; }

  /// A numeric array as doubles; a non-number element throws naming its path.
  std::vector<double> asDoubles() const {
    require(Kind::Array, "an array of numbers");
    std::vector<double> out;
    out.reserve(array_.size());
    for (const JsonValue& e : array_) out.push_back(e.asDouble());
    return out;
  }
  /// A numeric array of exactly n elements ("expected 3 numbers, got 2" otherwise).
  std::vector<double> asDoubles(std::size_t n) const {
    if (kind_ != Kind::Array)
      throw error("expected an array of " + std::to_string(n) + " numbers, got " + kindName(kind_));
    if (array_.size() != n)
      throw error("expected " + std::to_string(n) + " numbers, got " + std::to_string(array_.size()));
    return asDoubles();
  }
  /// An integer array as ints (each element as asInt()).
  std::vector<int> asInts() const {
    require(Kind::Array, "an array of integers");
    std::vector<int> out;
    out.reserve(array_.size());
    for (const JsonValue& e : array_) out.push_back(e.asInt());
    return out;
  }

  /// Number of elements or members; other kinds throw.
  std::size_t size() const {
    if (kind_ == Kind::Array) return array_.size();
    require(Kind::Object, "an array or an object");
    return object_.size();
  }
  /// The member named key, or nullptr when absent; throws when this is not an object. Linear.
  const JsonValue* find(const std::string& key) const {
    require(Kind::Object, "an object");
    for (const Member& m : object_)
      if (m.first == key) return &m.second;
    return nullptr;
  }
  JsonValue* find(const std::string& key) {
    return const_cast<JsonValue*>(static_cast<const JsonValue&>(*this).find(key));
  }
  bool contains(const std::string& key) const { return find(key) != nullptr; }
  /// The member named key; throws InvalidArgument naming the path when it is absent.
  const JsonValue& at(const std::string& key) const {
    if (const JsonValue* v = find(key)) return *v;
    std::string quoted;
    detail::jsonAppendQuoted(quoted, key);
    throw error("missing required member " + quoted);
  }
  JsonValue& at(const std::string& key) { return const_cast<JsonValue&>(static_cast<const JsonValue&>(*this).at(key)); }
  /// Element `index` of an array; throws InvalidArgument when out of range.
  const JsonValue& at(std::size_t index) const {
    require(Kind::Array, "an array");
    if (index >= array_.size())
      throw error("index " + std::to_string(index) + " out of range (array has " + std::to_string(array_.size()) +
                  " elements)");
    return array_[index];
  }
  JsonValue& at(std::size_t index) { return const_cast<JsonValue&>(static_cast<const JsonValue&>(*this).at(index)); }
  /// Same as at(index): checked (so `v[0]` never means a key).
  JsonValue& operator[](std::size_t index) { return at(index); }
  const JsonValue& operator[](std::size_t index) const { return at(index); }
  /// The member named key, appended as null when absent. A null value becomes an object first.
  JsonValue& operator[](const std::string& key) {
    if (JsonValue* v = findForWriting(key)) return *v;
    object_.emplace_back(key, JsonValue());
    return object_.back().second;
  }
  /// Appends to an array (a null value becomes an array first).
  void push_back(JsonValue v) {
    if (kind_ == Kind::Null) kind_ = Kind::Array;
    require(Kind::Array, "an array");
    array_.push_back(std::move(v));
  }
  /// Sets member key, replacing an existing one in place (a null value becomes an object first).
  void set(const std::string& key, JsonValue v) { (*this)[key] = std::move(v); }

  /// Optional members: the default when absent, the value when present; present with the
  /// wrong type (null included) still throws.
  double getDouble(const std::string& key, double def) const { const JsonValue* v = find(key); return v ? v->asDouble() : def; }
  int getInt(const std::string& key, int def) const { const JsonValue* v = find(key); return v ? v->asInt() : def; }
  std::string getString(const std::string& key, const std::string& def) const {
    const JsonValue* v = find(key);
    return v ? v->asString() : def;
  }
  bool getBool(const std::string& key, bool def) const { const JsonValue* v = find(key); return v ? v->asBool() : def; }

  /// Value equality, ignoring where values came from. Object member order does not matter;
  /// numbers compare by value (1 == 1.0, and an int64 equals a double only if exactly equal).
  friend bool operator==(const JsonValue& a, const JsonValue& b) {
    if (a.kind_ != b.kind_) return false;
    switch (a.kind_) {
      case Kind::Null: return true;
      case Kind::Bool: return a.bool_ == b.bool_;
      case Kind::Number: return numbersEqual(a, b);
      case Kind::String: return a.string_ == b.string_;
      case Kind::Array: return a.array_ == b.array_;
      case Kind::Object: {
        if (a.object_.size() != b.object_.size()) return false;
        const auto x = a.sortedMembers(), y = b.sortedMembers();
        for (std::size_t i = 0; i < x.size(); ++i)
          if (x[i]->first != y[i]->first || !(x[i]->second == y[i]->second)) return false;
        return true;
      }
    }
    return false;
  }
  friend bool operator!=(const JsonValue& a, const JsonValue& b) { return !(a == b); }

private:
  friend class detail::JsonParser;

  void require(Kind k, const char* expected) const {
    if (kind_ != k) throw error(std::string("expected ") + expected + ", got " + kindName(kind_));
  }
  JsonValue* findForWriting(const std::string& key) {
    if (kind_ == Kind::Null) kind_ = Kind::Object;
    return find(key);
  }
  std::vector<const Member*> sortedMembers() const {
    std::vector<const Member*> m;
    for (const Member& x : object_) m.push_back(&x);
    std::sort(m.begin(), m.end(), [](const Member* p, const Member* q) { return p->first < q->first; });
    return m;
  }
  static bool numbersEqual(const JsonValue& a, const JsonValue& b) {
    if (a.isInt_ && b.isInt_) return a.int_ == b.int_;
    if (!a.isInt_ && !b.isInt_) return a.number_ == b.number_;
    const JsonValue& i = a.isInt_ ? a : b;
    const double d = a.isInt_ ? b.number_ : a.number_;
    return d == std::trunc(d) && d >= -9223372036854775808.0 && d < 9223372036854775808.0 &&
           static_cast<std::int64_t>(d) == i.int_;
  }

  Kind kind_ = Kind::Null;
  bool bool_ = false;
  bool isInt_ = false;  // int_ holds the exact value
  double number_ = 0.0;
  std::int64_t int_ = 0;
  std::string string_;
  std::vector<JsonValue> array_;
  std::vector<Member> object_;
  // Provenance, for messages only (ignored by ==). The source name is shared by a document.
  std::shared_ptr<const std::string> source_;
  std::string path_;
  std::int64_t line_ = -1;
};

namespace detail {
/// Recursive-descent RFC 8259 parser. Lines are counted as whitespace is skipped (raw newlines
/// cannot occur anywhere else); columns are computed only when an error is raised.
class JsonParser {
public:
  JsonParser(const std::string& text, const std::string& source)
      : text_(text), source_(std::make_shared<const std::string>(source)) {}

  JsonValue parseDocument() {
    // RFC 8259 section 8.1: parsers may ignore a byte order mark; editors on Windows add one.
    if (text_.compare(0, 3, "\xEF\xBB\xBF") == 0) pos_ = lineStart_ = 3;
    skipSpace();
    if (atEnd()) fail("empty input, expected a JSON value");
    JsonValue root;
    parseValue(root, std::string(), 0);
    skipSpace();
    if (!atEnd()) fail("unexpected " + describeChar() + " after the JSON value");
    return root;
  }

private:
  bool atEnd() const { return pos_ >= text_.size(); }
  char peek() const { return atEnd() ? '\0' : text_[pos_]; }
  static bool isDigit(char c) { return c >= '0' && c <= '9'; }
  bool digitHere() const { return !atEnd() && isDigit(text_[pos_]); }

  [[noreturn]] void failAt(std::size_t pos, const std::string& what) const {
    std::size_t column = 1;  // in characters: UTF-8 continuation bytes do not count
    for (std::size_t i = lineStart_; i < pos && i < text_.size(); ++i)
      if ((static_cast<unsigned char>(text_[i]) & 0xC0) != 0x80) ++column;
    throw ParseError(*source_, line_, -1, "column " + std::to_string(column) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& what) const { failAt(pos_, what); }

  static std::string hexByte(unsigned char c) {
    static const char hex[] = "0123456789ABCDEF";
    return std::string("0x") + hex[c >> 4] + hex[c & 15];
  }
  std::string describeChar() const {
    const unsigned char c = static_cast<unsigned char>(text_[pos_]);
    return c >= 0x20 && c < 0x7F ? std::string("character '") + char(c) + "'" : "byte " + hexByte(c);
  }
  static std::string quote(const std::string& s) {
    std::string q;
    jsonAppendQuoted(q, s);
    return q;
  }

  void skipSpace() {
    for (; !atEnd(); ++pos_) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        lineStart_ = pos_ + 1;
      } else if (c != ' ' && c != '\t' && c != '\r') {
        break;
      }
    }
  }

  void parseValue(JsonValue& out, std::string path, int depth) {
    out.source_ = source_;
    out.path_ = std::move(path);
    out.line_ = line_;
    if (atEnd()) fail("unexpected end of input, expected a value");
    switch (text_[pos_]) {
      case '{': return parseObject(out, depth + 1);
      case '[': return parseArray(out, depth + 1);
      case '"':
        out.kind_ = JsonValue::Kind::String;
        out.string_ = parseString();
        return;
      case 't': literal("true"); out.kind_ = JsonValue::Kind::Bool; out.bool_ = true; return;
      case 'f': literal("false"); out.kind_ = JsonValue::Kind::Bool; return;
      case 'n': literal("null"); return;
      default:
        if (text_[pos_] == '-' || digitHere()) return parseNumber(out);
        if (text_.compare(pos_, 3, "NaN") == 0 || text_.compare(pos_, 8, "Infinity") == 0)
          fail("NaN and Infinity are not valid JSON");
        fail("unexpected " + describeChar() + ", expected a value");
    }
  }

  void literal(const char* word) {
    const std::size_t n = std::char_traits<char>::length(word);
    if (text_.compare(pos_, n, word) != 0) fail(std::string("invalid literal, expected '") + word + "'");
    pos_ += n;
  }

  void checkDepth(int depth) const {
    if (depth > jsonMaxDepth) fail("nesting deeper than " + std::to_string(jsonMaxDepth) + " levels");
  }

  /// After an element of an array (close = ']') or object ('}'): true when the closing bracket
  /// came (consumed), false after a comma.
  bool endOfElement(char close) {
    const char* what = close == ']' ? "' after array element" : "' after object member";
    skipSpace();
    if (atEnd()) fail(std::string("unexpected end of input, expected ',' or '") + close + what);
    if (text_[pos_] == close) {
      ++pos_;
      return true;
    }
    if (text_[pos_] != ',') fail(std::string("expected ',' or '") + close + what);
    ++pos_;
    skipSpace();
    if (peek() == close)
      fail(std::string(close == ']' ? "expected a value" : "expected a member name") +
           " after ',' (trailing commas are not allowed)");
    return false;
  }

  void parseArray(JsonValue& out, int depth) {
    checkDepth(depth);
    out.kind_ = JsonValue::Kind::Array;
    ++pos_;
    skipSpace();
    if (peek() == ']') { ++pos_; return; }
    for (;;) {
      std::string childPath = out.path_;
      jsonAppendIndex(childPath, out.array_.size());
      out.array_.emplace_back();
      parseValue(out.array_.back(), std::move(childPath), depth);
      if (endOfElement(']')) return;
    }
  }

  void parseObject(JsonValue& out, int depth) {
    checkDepth(depth);
    out.kind_ = JsonValue::Kind::Object;
    ++pos_;
    skipSpace();
    if (peek() == '}') { ++pos_; return; }
    std::unordered_set<std::string> seen;  // duplicate check for large objects (linear below 16)
    for (;;) {
      if (atEnd()) fail("unexpected end of input, expected a member name");
      if (text_[pos_] != '"') fail("expected a member name in double quotes");
      const std::size_t keyPos = pos_;
      std::string key = parseString();
      bool duplicate;
      if (out.object_.size() < 16) {
        duplicate = std::any_of(out.object_.begin(), out.object_.end(),
                                [&](const JsonValue::Member& m) { return m.first == key; });
      } else {
        if (seen.empty())
          for (const JsonValue::Member& m : out.object_) seen.insert(m.first);
        duplicate = !seen.insert(key).second;
      }
      if (duplicate) failAt(keyPos, "duplicate member name " + quote(key));
      skipSpace();
      if (peek() != ':') fail(std::string(atEnd() ? "unexpected end of input, " : "") + "expected ':' after member name " + quote(key));
      ++pos_;
      skipSpace();
      std::string childPath = out.path_;
      jsonAppendKey(childPath, key);
      out.object_.emplace_back(std::move(key), JsonValue());
      parseValue(out.object_.back().second, std::move(childPath), depth);
      if (endOfElement('}')) return;
    }
  }

  /// Four hex digits after "\u" at pos_ (which points at the backslash).
  std::uint32_t parseHex4() {
    if (text_.size() - pos_ < 6) fail("unexpected end of input in \\u escape");
    std::uint32_t v = 0;
    for (std::size_t i = pos_ + 2; i < pos_ + 6; ++i) {
      const char c = text_[i];
      const int d = isDigit(c) ? c - '0' : (c >= 'a' && c <= 'f') ? c - 'a' + 10 : (c >= 'A' && c <= 'F') ? c - 'A' + 10 : -1;
      if (d < 0) fail("\\u must be followed by four hex digits");
      v = v * 16 + std::uint32_t(d);
    }
    pos_ += 6;
    return v;
  }

  std::string parseString() {
    ++pos_;  // opening quote
    std::string s;
    for (;;) {
      // Copy the run of plain characters in one go.
      const std::size_t run = pos_;
      while (!atEnd()) {
        const unsigned char c = static_cast<unsigned char>(text_[pos_]);
        if (c == '"' || c == '\\' || c < 0x20) break;
        if (c < 0x80) { ++pos_; continue; }
        const std::size_t n = jsonUtf8Length(reinterpret_cast<const unsigned char*>(text_.data()) + pos_,
                                             text_.size() - pos_);
        if (n == 0) fail("invalid UTF-8 in string");
        pos_ += n;
      }
      s.append(text_, run, pos_ - run);
      if (atEnd()) fail("unexpected end of input in string");
      const unsigned char c = static_cast<unsigned char>(text_[pos_]);
      if (c == '"') { ++pos_; return s; }
      if (c < 0x20) fail("control character " + hexByte(c) + " in string (must be escaped)");
      // A backslash escape.
      if (pos_ + 1 >= text_.size()) fail("unexpected end of input in escape");
      const char e = text_[pos_ + 1];
      static const char from[] = "\"\\/bfnrt", to[] = "\"\\/\b\f\n\r\t";
      if (const char* f = e ? std::strchr(from, e) : nullptr) {
        s += to[f - from];
        pos_ += 2;
        continue;
      }
      if (e != 'u') fail(std::string("invalid escape '\\") + (e > 0x20 && e < 0x7F ? e : '?') + "'");
      const std::size_t escPos = pos_;
      std::uint32_t cp = parseHex4();
      if (cp >= 0xDC00 && cp <= 0xDFFF) failAt(escPos, "lone low surrogate in \\u escape");
      if (cp >= 0xD800 && cp <= 0xDBFF) {
        // UTF-16 surrogate pair: the low half must follow immediately.
        if (text_.compare(pos_, 2, "\\u") != 0) failAt(escPos, "lone high surrogate in \\u escape");
        const std::uint32_t lo = parseHex4();
        if (lo < 0xDC00 || lo > 0xDFFF) failAt(escPos, "high surrogate not followed by a low surrogate");
        cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
      }
      jsonAppendUtf8(s, cp);
    }
  }

  std::size_t skipDigits() {
    const std::size_t from = pos_;
    while (digitHere()) ++pos_;
    return pos_ - from;
  }

  void parseNumber(JsonValue& out) {
    const std::size_t start = pos_;
    const bool negative = text_[pos_] == '-';
    if (negative) ++pos_;
    if (!digitHere())
      fail(text_.compare(pos_, 8, "Infinity") == 0 ? "NaN and Infinity are not valid JSON" : "expected a digit after '-'");
    const std::size_t intPos = pos_;
    const std::size_t intDigits = skipDigits();
    if (text_[intPos] == '0' && intDigits > 1) failAt(start, "leading zeros are not allowed in numbers");
    std::size_t fracPos = pos_, fracDigits = 0;
    if (peek() == '.') {
      fracPos = ++pos_;
      if ((fracDigits = skipDigits()) == 0) fail("expected a digit after '.'");
    }
    std::int64_t exponent = 0;  // saturated: only its sign and rough size matter below
    if (peek() == 'e' || peek() == 'E') {
      ++pos_;
      const bool negExp = peek() == '-';
      if (peek() == '+' || peek() == '-') ++pos_;
      if (!digitHere()) fail("expected a digit in the exponent");
      for (; digitHere(); ++pos_) exponent = std::min<std::int64_t>(exponent * 10 + (text_[pos_] - '0'), 1000000000);
      if (negExp) exponent = -exponent;
    }
    const char* b = text_.data() + start;
    const char* e = text_.data() + pos_;
    out.kind_ = JsonValue::Kind::Number;
    const auto r = std::from_chars(b, e, out.number_);
    if (r.ec == std::errc::result_out_of_range) {
      // |x| > DBL_MAX, or x rounds to zero (fine): the decimal exponent of the first significant
      // digit tells which. Only rare literals get here, so the rescan costs nothing.
      std::int64_t lead = std::int64_t(intDigits) - 1;
      if (text_[intPos] == '0') {
        std::size_t k = 0;
        while (k < fracDigits && text_[fracPos + k] == '0') ++k;
        lead = -std::int64_t(k) - 1;
      }
      if (lead + exponent >= 0) failAt(start, "number out of range: " + std::string(b, e));
      out.number_ = negative ? -0.0 : 0.0;
    } else if (r.ec != std::errc() || r.ptr != e) {
      failAt(start, "invalid number");  // unreachable after the grammar check above
    }
    if (pos_ == intPos + intDigits) {  // no fraction, no exponent: keep the exact integer if it fits
      std::int64_t v = 0;
      const auto ri = std::from_chars(b, e, v);
      // "-0" stays a double so that its sign survives a round trip.
      if (ri.ec == std::errc() && ri.ptr == e && !(v == 0 && negative)) {
        out.isInt_ = true;
        out.int_ = v;
      }
    }
  }

  const std::string& text_;
  std::shared_ptr<const std::string> source_;
  std::size_t pos_ = 0;
  std::size_t lineStart_ = 0;
  std::int64_t line_ = 1;
};

/// Serialiser. Tracks the path as a chain of stack links so errors can name it at no cost.
class JsonWriter {
public:
  explicit JsonWriter(int indent) : indent_(indent) {}
  std::string out;

  struct Link {
    const Link* parent;
    const std::string* key;  // nullptr: array element `index`
    std::size_t index;
  };

  void write(const JsonValue& v, const Link* at, int depth) {
    switch (v.kind()) {
      case JsonValue::Kind::Null: out += "null"; break;
      case JsonValue::Kind::Bool: out += v.asBool() ? "true" : "false"; break;
      case JsonValue::Kind::Number:
        out += v.isInteger() ? std::to_string(v.asInt64()) : jsonFormatDouble(v.asDouble());
        break;
      case JsonValue::Kind::String: writeString(v.asString(), at); break;
      case JsonValue::Kind::Array:
      case JsonValue::Kind::Object: {
        const bool object = v.isObject();
        const std::size_t n = v.size();
        if (n == 0) {
          out += object ? "{}" : "[]";
          break;
        }
        checkDepth(depth + 1, at);
        out += object ? '{' : '[';
        for (std::size_t i = 0; i < n; ++i) {
          if (i) out += ',';
          newline(depth + 1);
          if (object) {
            const JsonValue::Member& m = v.asObject()[i];
            const Link link{at, &m.first, 0};
            writeString(m.first, &link);
            out += indent_ < 0 ? ":" : ": ";
            write(m.second, &link, depth + 1);
          } else {
            const Link link{at, nullptr, i};
            write(v.asArray()[i], &link, depth + 1);
          }
        }
        newline(depth);
        out += object ? '}' : ']';
        break;
      }
    }
  }

private:
  [[noreturn]] static void fail(const Link* at, const std::string& what) {
    std::vector<const Link*> chain;
    for (; at; at = at->parent) chain.push_back(at);
    std::string path;
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      if ((*it)->key)
        jsonAppendKey(path, *(*it)->key);
      else
        jsonAppendIndex(path, (*it)->index);
    }
    throw InvalidArgument("toJson: " + (path.empty() ? std::string("(root)") : path) + ": " + what);
  }
  static void checkDepth(int depth, const Link* at) {
    if (depth > jsonMaxDepth)
      fail(at, "nesting deeper than " + std::to_string(jsonMaxDepth) + " levels (readers would refuse it)");
  }
  void writeString(const std::string& s, const Link* at) {
    const auto* p = reinterpret_cast<const unsigned char*>(s.data());
    for (std::size_t i = 0; i < s.size();) {
      const std::size_t n = jsonUtf8Length(p + i, s.size() - i);
      if (n == 0) fail(at, "string is not valid UTF-8 (byte " + std::to_string(i) + ")");
      i += n;
    }
    jsonAppendQuoted(out, s);
  }
  void newline(int depth) {
    if (indent_ < 0) return;
    out += '\n';
    out.append(std::size_t(depth) * std::size_t(indent_), ' ');
  }
  int indent_;
};
}  // namespace detail

/// Parses a JSON text (RFC 8259, strictly). `sourceName` names the text in error messages and
/// in the values' provenance. Throws ParseError (line, and column in the message).
inline JsonValue parseJson(const std::string& text, const std::string& sourceName = "<json>") {
  return detail::JsonParser(text, sourceName).parseDocument();
}

/// Reads and parses a JSON file. Only regular files up to 1 GiB are accepted (directories,
/// devices and FIFOs throw IOError); syntax errors throw ParseError naming `path`.
inline JsonValue readJsonFile(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw IOError(path, "cannot open for reading: " + (ec ? ec.message() : "not found"));
  if (!fs::is_regular_file(st)) throw IOError(path, "not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw IOError(path, "cannot determine file size: " + ec.message());
  if (size > detail::jsonMaxFileSize) throw IOError(path, "larger than the 1 GiB limit for JSON files");
  return parseJson(readFileBytes(path), path);
}

/// Checks a versioned file's header: `doc` must be an object whose "format" is `format` and whose
/// "version" (an integer; absent means 1, the files written before versions were checked) is one
/// of `supported`. Throws ParseError naming the file, the version found and those supported.
inline void requireFormatVersion(const JsonValue& doc, const std::string& format, std::initializer_list<int> supported) {
  const std::string file = doc.sourceName();
  if (!doc.isObject()) throw ParseError(file, doc.line(), -1, "expected a JSON object (a \"" + format + "\" file)");
  const JsonValue* f = doc.find("format");
  if (!f || !f->isString() || f->asString() != format)
    throw ParseError(file, f ? f->line() : doc.line(), -1,
                     "format is " + (f ? (f->isString() ? "\"" + f->asString() + "\"" : std::string("not a string")) : std::string("missing")) +
                         ", expected \"" + format + "\"");
  std::string list;
  for (int v : supported) list += (list.empty() ? "" : ", ") + std::to_string(v);
  int version = 1;
  if (const JsonValue* v = doc.find("version")) {
    if (!v->isInteger()) throw ParseError(file, v->line(), -1, "\"version\" must be an integer (supported: " + list + ")");
    version = int(v->asInt64());
  }
  for (int v : supported)
    if (v == version) return;
  throw ParseError(file, doc.find("version")->line(), -1,
                   "\"" + format + "\" version " + std::to_string(version) + " is not supported (this morphage reads version " + list +
                       "); a newer morphage wrote it?");
}

/// Throws ParseError naming the file, line and member when `obj` has a member not in `allowed`,
/// so a typo ("textrue") is an error rather than a silently missing part.
inline void requireKnownMembers(const JsonValue& obj, std::initializer_list<const char*> allowed) {
  for (const auto& m : obj.asObject()) {
    bool known = false;
    for (const char* a : allowed) known = known || m.first == a;
    if (known) continue;
    std::string list;
    for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    throw ParseError(obj.sourceName(), m.second.line(), -1,
                     "unknown member \"" + m.first + "\"" + (obj.path().empty() ? "" : " in " + obj.path()) + " (expected one of: " + list + ")");
  }
}

/// Serialises v. `indent` >= 0: one element per line, indented by that many spaces per level
/// (at most 16); < 0: compact, one line. Members keep their order; numbers are written as exact
/// integers or shortest round-trip doubles. Throws InvalidArgument (naming the path) for strings
/// that are not valid UTF-8 and nesting deeper than 512, which no reader would accept.
inline std::string toJson(const JsonValue& v, int indent = 2) {
  if (indent > 16) throw InvalidArgument("toJson: indent " + std::to_string(indent) + " is larger than 16");
  detail::JsonWriter w(indent);
  w.write(v, nullptr, 0);
  return std::move(w.out);
}

/// Writes toJson(v, indent) and a final newline to `path` atomically (temporary + rename); the
/// text is built before the file is touched, so a value that cannot be written changes nothing.
inline void writeJsonFile(const std::string& path, const JsonValue& v, int indent = 2) {
  const std::string text = toJson(v, indent) + "\n";
  writeAtomically(path, [&](std::ostream& out) { out.write(text.data(), std::streamsize(text.size())); });
}

}  // namespace morphage
