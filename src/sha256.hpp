// SHA-256 (FIPS 180-4) through OpenSSL's libcrypto: the digests of the files a run read and
// wrote (its manifest), and the checksums of shard results and job pieces.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace uampc {

// A digest over several pieces of data, in order: update() them, then hex() once.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  Sha256& update(std::string_view data);
  // The digest as 64 lowercase hexadecimal digits; the object takes no more data after it.
  std::string hex();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

std::string sha256_hex(std::string_view data);

// The digest of a file's bytes, read in blocks (a file of any size, in constant memory).
// Throws a run Error naming the file when it cannot be opened or read.
std::string sha256_file(const std::filesystem::path& file);

// True for 64 lowercase hexadecimal digits, the form hex() writes.
bool is_sha256_hex(std::string_view text);

}  // namespace uampc
