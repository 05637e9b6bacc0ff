#include "sha256.hpp"

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>

#include <fmt/format.h>
#include <openssl/evp.h>

#include "error.hpp"

namespace uampc {

struct Sha256::State {
  EVP_MD_CTX* ctx = nullptr;
  bool done = false;
};

namespace {

// Fetched once: OpenSSL 3 looks the algorithm up among its providers at every implicit
// fetch (EVP_sha256() in EVP_DigestInit_ex), which costs more than hashing a small file.
const EVP_MD* sha256_method() {
  static EVP_MD* const md = EVP_MD_fetch(nullptr, "SHA256", nullptr);
  return md;
}

}  // namespace

Sha256::Sha256() : state_(std::make_unique<State>()) {
  state_->ctx = EVP_MD_CTX_new();
  if (!state_->ctx || !sha256_method() || EVP_DigestInit_ex(state_->ctx, sha256_method(), nullptr) != 1) {
    EVP_MD_CTX_free(state_->ctx);
    throw run_error("SHA-256: OpenSSL's libcrypto cannot start a digest");
  }
}

Sha256::~Sha256() { EVP_MD_CTX_free(state_->ctx); }

Sha256& Sha256::update(std::string_view data) {
  if (state_->done) throw run_error("SHA-256: data added after the digest was taken");
  if (!data.empty() && EVP_DigestUpdate(state_->ctx, data.data(), data.size()) != 1)
    throw run_error("SHA-256: OpenSSL's libcrypto failed to digest {} bytes", data.size());
  return *this;
}

std::string Sha256::hex() {
  if (state_->done) throw run_error("SHA-256: the digest was already taken");
  std::array<unsigned char, EVP_MAX_MD_SIZE> md{};
  unsigned int n = 0;
  if (EVP_DigestFinal_ex(state_->ctx, md.data(), &n) != 1 || n != 32)
    throw run_error("SHA-256: OpenSSL's libcrypto failed to finish the digest");
  state_->done = true;
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out(2 * n, '0');
  for (unsigned int i = 0; i < n; ++i) {
    out[2 * i] = kDigits[md[i] >> 4];
    out[2 * i + 1] = kDigits[md[i] & 0xf];
  }
  return out;
}

std::string sha256_hex(std::string_view data) { return Sha256().update(data).hex(); }

std::string sha256_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw run_error("{}: cannot read it for its SHA-256 digest: {}", file.string(), std::strerror(errno));
  Sha256 h;
  std::array<char, 1 << 16> block;
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    h.update(std::string_view(block.data(), static_cast<std::size_t>(in.gcount())));
  }
  if (in.bad()) throw run_error("{}: reading it for its SHA-256 digest failed", file.string());
  return h.hex();
}

bool is_sha256_hex(std::string_view text) {
  return text.size() == 64 && text.find_first_not_of("0123456789abcdef") == std::string_view::npos;
}

}  // namespace uampc
