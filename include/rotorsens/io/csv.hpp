#pragma once
/// \file csv.hpp
/// CSV cells as rotorsens writes them (sweep points and tracks, analyze's per-mode table).

#include <string>

namespace rotorsens::io {

/// A number to `digits` significant digits; a non-finite one is an empty cell (as JSON's null).
/// 17 digits give the double back exactly (the JSON's value).
std::string csvNumber(double x, int digits = 12);

/// Text, quoted where it holds a comma, quote or newline (quotes doubled, newlines as spaces).
std::string csvText(const std::string& text);

}  // namespace rotorsens::io
