#pragma once
/// \file atomic_file.hpp
/// Result files appear whole or not at all: written to a temporary beside the target, then renamed.

#include <string>

namespace rotorsens::io {

/// Writes `content` to `path` atomically (through a symbolic link, to the file it names); throws
/// std::runtime_error naming the path on failure, and where `path` exists but is not a regular file
/// (a device such as /dev/null, a FIFO, a socket), which is never replaced.
void writeFileAtomically(const std::string& path, const std::string& content);

}  // namespace rotorsens::io
