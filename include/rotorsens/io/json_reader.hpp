#pragma once
/// \file json_reader.hpp
/// Reading a JSON spec with every problem reported at once, each naming its JSON path, the value
/// found and what was expected. The only string-keyed layer of rotorsens.

#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rotorsens::io {

using Json = nlohmann::json;

/// One problem in a spec.
struct SpecIssue {
  std::string path;      ///< e.g. "/model/parameters/lock_number"
  std::string found;     ///< the offending value (compact JSON) or "missing"
  std::string expected;  ///< what would have been accepted
};

/// A spec with one or more problems; what() lists them all, one per line.
class SpecError : public std::runtime_error {
 public:
  explicit SpecError(std::vector<SpecIssue> issues);
  const std::vector<SpecIssue>& issues() const { return issues_; }

 private:
  std::vector<SpecIssue> issues_;
};

/// Collects issues while a spec is read.
class SpecIssues {
 public:
  void add(std::string path, std::string found, std::string expected);
  bool empty() const { return issues_.empty(); }
  /// Throws SpecError if any issue was recorded.
  void throwIfAny() const;

 private:
  std::vector<SpecIssue> issues_;
};

/// A number as messages print it (shortest of the default stream format: 0.05, 1e-06).
std::string formatNumber(double x);

/// A value found in a spec as a message shows it: its JSON text, at most 60 characters.
std::string describeValue(const Json& value);

/// "a number in [0, 1]", "a number > 0", ... as the messages of JsonReader::number say it.
std::string rangeDescription(double lower, double upper, bool open_lower, bool open_upper = false);

/// The first JSON path where `a` and `b` differ ("" if they are equal; numbers compare by value).
std::string firstDifference(const Json& a, const Json& b, const std::string& path = "");

/// Closest candidate by edit distance, else the shortest one that `word` is a prefix of (a truncated
/// key, at least 4 characters), or "" if none is close.
std::string didYouMean(const std::string& word, const std::vector<std::string>& candidates);

/// A view of one JSON object in a spec. Reading a missing optional key returns the default;
/// a wrong type or out-of-range value records an issue and returns the default.
class JsonReader {
 public:
  JsonReader(const Json& node, std::string path, SpecIssues& issues);

  const std::string& path() const { return path_; }
  bool isObject() const { return node_->is_object(); }
  bool has(const std::string& key) const;
  const Json& raw() const { return *node_; }

  double number(const std::string& key, double fallback,
                double lower = -std::numeric_limits<double>::infinity(),
                double upper = std::numeric_limits<double>::infinity(), bool required = false,
                bool open_lower = false);
  long integer(const std::string& key, long fallback, long lower, long upper);
  bool boolean(const std::string& key, bool fallback);
  /// A string that must be one of `allowed` (when non-empty).
  std::string text(const std::string& key, const std::string& fallback,
                   const std::vector<std::string>& allowed = {}, bool required = false);
  std::vector<std::string> textList(const std::string& key, const std::vector<std::string>& allowed);
  /// A nested object (an empty one, with an issue, if the key holds something else).
  JsonReader object(const std::string& key, bool required = false);
  /// Records an issue for every key not in `known`, with a did-you-mean.
  void rejectUnknownKeys(const std::vector<std::string>& known);
  void issue(const std::string& key, const std::string& expected);

 private:
  std::string childPath(const std::string& key) const;
  std::string foundAt(const std::string& key) const;

  const Json* node_;
  std::string path_;
  SpecIssues* issues_;
  static const Json& emptyObject();
};

/// Parses text as JSON; a syntax error becomes a SpecError naming the byte offset.
Json parseJsonText(const std::string& text, const std::string& source);

/// Reads and parses a file; a missing file or syntax error becomes a SpecError.
Json readJsonFile(const std::string& path);

}  // namespace rotorsens::io
