#include "rotorsens/io/csv.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

namespace rotorsens::io {

std::string csvNumber(double x, int digits) {
  if (!std::isfinite(x)) return "";
  std::ostringstream out;
  out << std::setprecision(digits) << x;
  return out.str();
}

std::string csvText(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : c == '\n' ? std::string(" ") : std::string(1, c);
  return quoted + "\"";
}

}  // namespace rotorsens::io
