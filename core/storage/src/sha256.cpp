// SPDX-License-Identifier: Apache-2.0
// SHA-256 through OpenSSL's EVP interface, the only file that includes an OpenSSL header.
//
// Why OpenSSL (libssl-dev's libcrypto) and not Crypto++ or a hash of our own: it is the most
// closely watched crypto library Debian ships (security-supported, FIPS-reviewed code paths), its
// EVP digest calls have been stable from 1.1 to 3.x, it picks the CPU's SHA instructions
// (x86 SHA-NI, ARMv8 crypto extensions) at run time, which matters for hashing an avatar set on
// the booth's ARM board, and it is a C library, so it sits behind this one file with RAII like
// every other vendor C library of the booth.

#include "booth/storage/sha256.hpp"

#include "booth/config/errors.hpp"

#include <openssl/evp.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <vector>

#include "booth/storage/file_io.hpp"

namespace booth::storage {
namespace {

struct CtxFree {
  void operator()(EVP_MD_CTX* ctx) const { EVP_MD_CTX_free(ctx); }
};
using Ctx = std::unique_ptr<EVP_MD_CTX, CtxFree>;

Ctx start() {
  Ctx ctx(EVP_MD_CTX_new());
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) {
    throw booth::InternalError("sha256: OpenSSL could not start a SHA-256 digest");
  }
  return ctx;
}

void update(EVP_MD_CTX* ctx, const char* data, std::size_t n) {
  if (EVP_DigestUpdate(ctx, data, n) != 1)
    throw booth::InternalError("sha256: digest update failed");
}

std::string finish(EVP_MD_CTX* ctx) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int size = 0;
  if (EVP_DigestFinal_ex(ctx, digest.data(), &size) != 1) {
    throw booth::InternalError("sha256: digest final failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * static_cast<std::size_t>(size));
  for (unsigned int i = 0; i < size; ++i) {
    out += kHex[digest[i] >> 4];
    out += kHex[digest[i] & 0x0f];
  }
  return out;
}

}  // namespace

std::string sha256_hex(std::string_view bytes) {
  Ctx ctx = start();
  update(ctx.get(), bytes.data(), bytes.size());
  return finish(ctx.get());
}

std::string sha256_file(const std::filesystem::path& path) {
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw FileError(path.string() + ": hash: cannot open: " +
                    (errno != 0 ? std::strerror(errno) : "unknown error"));
  }
  Ctx ctx = start();
  std::vector<char> block(1 << 20);
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    update(ctx.get(), block.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw FileError(path.string() + ": hash: read failed");
  return finish(ctx.get());
}

std::string sha256_fd(int fd, const std::filesystem::path& name) {
  Ctx ctx = start();
  std::vector<char> block(1 << 20);
  for (;;) {
    const ssize_t n = ::read(fd, block.data(), block.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      throw FileError(name.string() + ": hash: read failed: " + std::strerror(err), err);
    }
    if (n == 0) break;
    update(ctx.get(), block.data(), static_cast<std::size_t>(n));
  }
  return finish(ctx.get());
}

}  // namespace booth::storage
