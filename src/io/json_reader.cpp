#include "rotorsens/io/json_reader.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace rotorsens::io {
namespace {

std::string joinMessage(const std::vector<SpecIssue>& issues) {
  std::ostringstream out;
  out << issues.size() << (issues.size() == 1 ? " problem" : " problems") << " in the spec:";
  for (const auto& issue : issues)
    out << "\n  " << (issue.path.empty() ? "/" : issue.path) << ": found " << issue.found
        << ", expected " << issue.expected;
  return out.str();
}

size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The JSON text of `value`, written only as far as `limit` characters. Json::dump recursed once per
// nesting level: a spec of 70 000 nested arrays (a value of a known key, or an unknown key's)
// overflowed the stack where its problem was described (SIGSEGV, exit 139). Containers below 32
// levels are written "[...]" / "{...}", and a long value is not written whole only to be cut.
void appendShort(const Json& value, std::string& out, size_t limit, int depth) {
  if (out.size() > limit) return;
  if (!value.is_structured()) {
    out += value.dump();
    return;
  }
  const bool array = value.is_array();
  if (depth >= 32) {
    out += array ? "[...]" : "{...}";
    return;
  }
  out += array ? '[' : '{';
  bool first = true;
  for (auto it = value.begin(); it != value.end() && out.size() <= limit; ++it) {
    if (!first) out += ',';
    first = false;
    if (!array) out += Json(it.key()).dump() + ':';
    appendShort(it.value(), out, limit, depth + 1);
  }
  out += array ? ']' : '}';
}

}  // namespace

std::string describeValue(const Json& value) {
  std::string text;
  appendShort(value, text, 60, 0);
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

std::string formatNumber(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

std::string rangeDescription(double lower, double upper, bool open_lower, bool open_upper) {
  if (std::isfinite(lower) && std::isfinite(upper))
    return std::string("a number ") + (open_lower ? "in (" : "in [") + formatNumber(lower) + ", " + formatNumber(upper) +
           (open_upper ? ")" : "]");
  if (std::isfinite(lower)) return std::string("a number ") + (open_lower ? "> " : ">= ") + formatNumber(lower);
  if (std::isfinite(upper)) return std::string("a number ") + (open_upper ? "< " : "<= ") + formatNumber(upper);
  return "a finite number";
}

SpecError::SpecError(std::vector<SpecIssue> issues)
    : std::runtime_error(joinMessage(issues)), issues_(std::move(issues)) {}

void SpecIssues::add(std::string path, std::string found, std::string expected) {
  issues_.push_back({std::move(path), std::move(found), std::move(expected)});
}

void SpecIssues::throwIfAny() const {
  if (!issues_.empty()) throw SpecError(issues_);
}

std::string didYouMean(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_distance = std::max<size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    const size_t d = editDistance(word, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  // A truncated key ("relative_tol" for "relative_tolerance") is further than the edit-distance
  // limit from its full form, yet unambiguous: the shortest key it begins.
  if (best.empty() && word.size() >= 4)
    for (const auto& c : candidates)
      if (c.size() > word.size() && c.compare(0, word.size(), word) == 0 && (best.empty() || c.size() < best.size()))
        best = c;
  return best;
}

const Json& JsonReader::emptyObject() {
  static const Json empty = Json::object();
  return empty;
}

JsonReader::JsonReader(const Json& node, std::string path, SpecIssues& issues)
    : node_(&node), path_(std::move(path)), issues_(&issues) {}

std::string JsonReader::childPath(const std::string& key) const { return path_ + "/" + key; }

bool JsonReader::has(const std::string& key) const {
  return node_->is_object() && node_->contains(key);
}

std::string JsonReader::foundAt(const std::string& key) const {
  return has(key) ? describeValue(node_->at(key)) : "missing";
}

void JsonReader::issue(const std::string& key, const std::string& expected) {
  issues_->add(childPath(key), foundAt(key), expected);
}

double JsonReader::number(const std::string& key, double fallback, double lower, double upper,
                          bool required, bool open_lower) {
  if (!has(key)) {
    if (required) issue(key, "a number");
    return fallback;
  }
  const Json& v = node_->at(key);
  if (!v.is_number()) {
    issue(key, "a number");
    return fallback;
  }
  const double x = v.get<double>();
  const bool below = open_lower ? !(x > lower) : !(x >= lower);
  if (!std::isfinite(x) || below || !(x <= upper)) {
    const std::string range = rangeDescription(lower, upper, open_lower);
    issue(key, range);
    return fallback;
  }
  return x;
}

long JsonReader::integer(const std::string& key, long fallback, long lower, long upper) {
  if (!has(key)) return fallback;
  const Json& v = node_->at(key);
  if (!v.is_number_integer() || v.get<long>() < lower || v.get<long>() > upper) {
    issue(key, "an integer in [" + std::to_string(lower) + ", " + std::to_string(upper) + "]");
    return fallback;
  }
  return v.get<long>();
}

bool JsonReader::boolean(const std::string& key, bool fallback) {
  if (!has(key)) return fallback;
  const Json& v = node_->at(key);
  if (!v.is_boolean()) {
    issue(key, "true or false");
    return fallback;
  }
  return v.get<bool>();
}

static std::string oneOf(const std::vector<std::string>& allowed) {
  std::string text = "one of";
  for (const auto& a : allowed) text += " \"" + a + "\"";
  return text;
}

std::string JsonReader::text(const std::string& key, const std::string& fallback,
                             const std::vector<std::string>& allowed, bool required) {
  if (!has(key)) {
    if (required) issue(key, allowed.empty() ? "a string" : oneOf(allowed));
    return fallback;
  }
  const Json& v = node_->at(key);
  if (!v.is_string()) {
    issue(key, allowed.empty() ? "a string" : oneOf(allowed));
    return fallback;
  }
  const std::string s = v.get<std::string>();
  if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
    const std::string guess = didYouMean(s, allowed);
    issue(key, oneOf(allowed) + (guess.empty() ? "" : " (did you mean \"" + guess + "\"?)"));
    return fallback;
  }
  return s;
}

std::vector<std::string> JsonReader::textList(const std::string& key,
                                              const std::vector<std::string>& allowed) {
  std::vector<std::string> out;
  if (!has(key)) return out;
  const Json& v = node_->at(key);
  if (!v.is_array()) {
    issue(key, "an array of strings");
    return out;
  }
  for (size_t i = 0; i < v.size(); ++i) {
    const std::string path = childPath(key) + "/" + std::to_string(i);
    if (!v[i].is_string()) {
      issues_->add(path, describeValue(v[i]), "a string");
      continue;
    }
    const std::string s = v[i].get<std::string>();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
      const std::string guess = didYouMean(s, allowed);
      issues_->add(path, describeValue(v[i]),
                   oneOf(allowed) + (guess.empty() ? "" : " (did you mean \"" + guess + "\"?)"));
      continue;
    }
    if (std::find(out.begin(), out.end(), s) != out.end()) {
      issues_->add(path, describeValue(v[i]), "no duplicates");
      continue;
    }
    out.push_back(s);
  }
  return out;
}

JsonReader JsonReader::object(const std::string& key, bool required) {
  if (!has(key)) {
    if (required) issue(key, "an object");
    return JsonReader(emptyObject(), childPath(key), *issues_);
  }
  const Json& v = node_->at(key);
  if (!v.is_object()) {
    issue(key, "an object");
    return JsonReader(emptyObject(), childPath(key), *issues_);
  }
  return JsonReader(v, childPath(key), *issues_);
}

void JsonReader::rejectUnknownKeys(const std::vector<std::string>& known) {
  if (!node_->is_object()) return;
  for (const auto& item : node_->items()) {
    if (std::find(known.begin(), known.end(), item.key()) != known.end()) continue;
    const std::string guess = didYouMean(item.key(), known);
    issues_->add(childPath(item.key()), describeValue(item.value()),
                 "no such key" + (guess.empty() ? std::string() : " (did you mean \"" + guess + "\"?)"));
  }
}

Json parseJsonText(const std::string& text, const std::string& source) {
  // A key given twice in one object is not an error to the JSON library, which keeps the last
  // value: `"lock_number": 6, "lock_number": 12` silently ran with 12. Each one is reported at its
  // path, the container's position tracked through the parser's events.
  struct Frame {
    bool array = false;
    long index = 0;             // array: elements completed so far
    std::string key;            // object: the key being read
    std::vector<std::string> keys;
  };
  std::vector<Frame> frames;
  std::vector<SpecIssue> duplicates;
  const auto path = [&frames]() {
    std::string out;
    for (size_t f = 0; f + 1 < frames.size(); ++f)
      out += "/" + (frames[f].array ? std::to_string(frames[f].index) : frames[f].key);
    return out;
  };
  const auto elementDone = [&frames]() {
    if (!frames.empty() && frames.back().array) ++frames.back().index;
  };
  const Json::parser_callback_t track = [&](int, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start: frames.push_back({}); break;
      case Json::parse_event_t::array_start: frames.push_back({true, 0, {}, {}}); break;
      case Json::parse_event_t::key: {
        Frame& frame = frames.back();
        frame.key = parsed.get<std::string>();
        if (std::find(frame.keys.begin(), frame.keys.end(), frame.key) != frame.keys.end())
          duplicates.push_back({path() + "/" + frame.key, "the key \"" + frame.key + "\" a second time",
                                "each key once in an object (a repeated key would silently replace the first value)"});
        else
          frame.keys.push_back(frame.key);
        break;
      }
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        frames.pop_back();
        elementDone();
        break;
      case Json::parse_event_t::value: elementDone(); break;
    }
    return true;
  };
  Json json;
  try {
    json = Json::parse(text, track);
  } catch (const Json::exception& error) {
    // parse_error for syntax, out_of_range for a number beyond double (found by the fuzzer).
    throw SpecError({{"", source + " is not valid JSON", std::string("JSON (") + error.what() + ")"}});
  }
  if (!duplicates.empty()) throw SpecError(duplicates);
  return json;
}

Json readJsonFile(const std::string& path) {
  // A directory opens as a stream that reads nothing: it was reported as not valid JSON
  // ("unexpected end of input"), as if the file were empty.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw SpecError({{"", "'" + path + "', which is a directory", "a JSON spec file"}});
  std::ifstream in(path);
  if (!in) throw SpecError({{"", "no readable file '" + path + "'", "a JSON spec file"}});
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parseJsonText(buffer.str(), "'" + path + "'");
}

std::string firstDifference(const Json& a, const Json& b, const std::string& path) {
  if (a.is_number() && b.is_number()) return a == b ? "" : (path.empty() ? "/" : path);  // 64 == 64u == 64.0
  if (a.type() != b.type()) return path.empty() ? "/" : path;
  if (a.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (!b.contains(key)) return path + "/" + key;
      const std::string d = firstDifference(value, b.at(key), path + "/" + key);
      if (!d.empty()) return d;
    }
    for (const auto& [key, value] : b.items())
      if (!a.contains(key)) return path + "/" + key;
    return "";
  }
  if (a.is_array()) {
    if (a.size() != b.size()) return path.empty() ? "/" : path;
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string d = firstDifference(a[i], b[i], path + "/" + std::to_string(i));
      if (!d.empty()) return d;
    }
    return "";
  }
  return a == b ? "" : (path.empty() ? "/" : path);
}


}  // namespace rotorsens::io
