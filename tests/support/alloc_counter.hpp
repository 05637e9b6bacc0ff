// Counts the heap allocations of the whole process (every thread) while an
// AllocationCounter is alive, for the tests that show a hot path does not allocate.
//
// Include it in exactly ONE translation unit of a test executable: it defines the
// process's allocation entry points.
//
// What is counted is every heap block, whatever asked for it: operator new in all its
// forms (they end in malloc or aligned_alloc in libstdc++), and Eigen's dynamic-size
// matrices, which call std::malloc directly and which a replaced operator new would not
// see. Two ways, one per build:
//   - the ordinary build interposes malloc, calloc, realloc, aligned_alloc and
//     posix_memalign and forwards them to glibc's own entry points (__libc_malloc, ...);
//   - under AddressSanitizer (or another sanitizer that owns the allocator: TSan, MSan),
//     the allocator is the sanitizer's, which an interposed malloc would bypass (ASan
//     could not even start, and every free would be of a block it does not know); there
//     the count comes from the sanitizer's own allocation hook
//     (__sanitizer_install_malloc_and_free_hooks), called for every block it hands out.
// Either way the checks keep their meaning; kAllocatorSanitized says which way is in use.
// Such a sanitizer also reserves terabytes of address space for its shadow memory at
// start-up, so a test cannot bound the address space (RLIMIT_AS) under it.
#pragma once

#include <atomic>
#include <cerrno>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define UAMPC_SANITIZED_ALLOCATOR 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define UAMPC_SANITIZED_ALLOCATOR 1
#endif
#endif

namespace uampc::testing {

namespace alloc_detail {
inline std::atomic<int> counters{0};  // AllocationCounters alive
inline std::atomic<long> allocations{0};
inline void note() noexcept {
  if (counters.load(std::memory_order_relaxed) > 0) allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace alloc_detail

#ifdef UAMPC_SANITIZED_ALLOCATOR
inline constexpr bool kAllocatorSanitized = true;
#else
inline constexpr bool kAllocatorSanitized = false;
#endif

// Counts from its construction until stop() (or its end): stop() returns the number of
// heap blocks the process allocated meanwhile, and later calls return the same number.
// Counters may nest; each counts its own span.
class AllocationCounter {
 public:
  AllocationCounter() noexcept {
    alloc_detail::counters.fetch_add(1, std::memory_order_seq_cst);
    start_ = alloc_detail::allocations.load(std::memory_order_seq_cst);
  }
  ~AllocationCounter() { stop(); }
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  long stop() noexcept {
    if (running_) {
      count_ = alloc_detail::allocations.load(std::memory_order_seq_cst) - start_;
      running_ = false;
      alloc_detail::counters.fetch_sub(1, std::memory_order_seq_cst);
    }
    return count_;
  }

 private:
  long start_ = 0;
  long count_ = 0;
  bool running_ = true;
};

}  // namespace uampc::testing

#ifdef UAMPC_SANITIZED_ALLOCATOR

// Exported by libasan (and libtsan, libmsan); not in GCC's sanitizer headers.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void uampc_on_malloc(const volatile void*, std::size_t) { uampc::testing::alloc_detail::note(); }
void uampc_on_free(const volatile void*) {}
[[maybe_unused]] const int uampc_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(uampc_on_malloc, uampc_on_free);
}  // namespace

#else

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);

void* malloc(std::size_t size) noexcept {
  uampc::testing::alloc_detail::note();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  uampc::testing::alloc_detail::note();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  uampc::testing::alloc_detail::note();
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  uampc::testing::alloc_detail::note();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  uampc::testing::alloc_detail::note();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}

#endif
