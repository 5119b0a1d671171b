#include "rotorsens/io/csv.hpp"

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <sstream>

namespace rotorsens::io {

std::string csvNumber(double x, int digits) {
  if (!std::isfinite(x)) return "";
  const auto format = [x](int d) {
    std::ostringstream out;
    out << std::setprecision(d) << x;
    return out.str();
  };
  if (digits > 0) return format(digits);
  // The sweep's tables held 12 digits, so a cell was not its JSON's number (−0.375 for
  // −0.3749999999998886, the methods' derivatives equal where they differ by 1e-12).
  for (int d = 15; d < 17; ++d)
    if (const std::string text = format(d); std::strtod(text.c_str(), nullptr) == x) return text;
  return format(17);
}

std::string csvText(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : c == '\n' ? std::string(" ") : std::string(1, c);
  return quoted + "\"";
}

}  // namespace rotorsens::io
