// SPDX-License-Identifier: Apache-2.0
#pragma once
// SHA-256 digests of bytes and files, as lowercase hex (64 characters): what a LOD set's manifest
// records for each file and what a verified copy checks against.

#include <filesystem>
#include <string>
#include <string_view>

namespace booth::storage {

// SHA-256 of `bytes`, lowercase hex. O(n).
[[nodiscard]] std::string sha256_hex(std::string_view bytes);

// SHA-256 of a file's contents, read in 1 MiB blocks, lowercase hex. Throws FileError
// (file_io.hpp) naming the file when it cannot be read.
[[nodiscard]] std::string sha256_file(const std::filesystem::path& path);

// SHA-256 of what is left to read from the open file descriptor `fd`, in 1 MiB blocks, lowercase
// hex. `name` is for the message of the FileError thrown when a read fails.
[[nodiscard]] std::string sha256_fd(int fd, const std::filesystem::path& name);

}  // namespace booth::storage
