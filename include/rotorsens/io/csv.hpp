#pragma once
/// \file csv.hpp
/// CSV cells as rotorsens writes them (sweep points and tracks, analyze's per-mode table).

#include <string>

namespace rotorsens::io {

/// A number to `digits` significant digits, or (0, the default) the shortest decimal of 15 to 17
/// significant digits that reads back as the same double: the JSON's value (0.3, not
/// 0.29999999999999999). A non-finite number is an empty cell (as JSON's null). 17 digits always
/// give the double back exactly.
std::string csvNumber(double x, int digits = 0);

/// Text, quoted where it holds a comma, quote or newline (quotes doubled, newlines as spaces).
std::string csvText(const std::string& text);

}  // namespace rotorsens::io
