#include "alloc_counter.hpp"

#include <cstdlib>
#include <new>

namespace {
thread_local std::uint64_t t_count = 0;
thread_local bool t_active = false;

inline void note() noexcept {
  if (t_active) ++t_count;
}
}  // namespace

namespace walker::test {

AllocationCounter::AllocationCounter() noexcept : start_(t_count), was_active_(t_active) {
  t_active = true;
}
AllocationCounter::~AllocationCounter() {
  t_active = was_active_;
}
std::uint64_t AllocationCounter::count() const noexcept {
  return t_count - start_;
}

}  // namespace walker::test

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define WALKER_COUNT_MALLOC 0
#else
#define WALKER_COUNT_MALLOC 1
#endif

#if WALKER_COUNT_MALLOC
// glibc's allocator under its internal names: the replacements below forward to them.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  note();
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
void free(void* p) {
  __libc_free(p);
}
void* memalign(std::size_t a, std::size_t n) {
  note();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  note();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  note();
  void* p = __libc_memalign(a, n);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
namespace {
inline void* rawAlloc(std::size_t n) noexcept {
  return __libc_malloc(n == 0 ? 1 : n);
}
inline void* rawAlignedAlloc(std::size_t n, std::size_t a) noexcept {
  return __libc_memalign(a, n == 0 ? 1 : n);
}
inline void rawFree(void* p) noexcept {
  __libc_free(p);
}
}  // namespace
#else
namespace {
inline void* rawAlloc(std::size_t n) noexcept {
  return std::malloc(n == 0 ? 1 : n);
}
inline void* rawAlignedAlloc(std::size_t n, std::size_t a) noexcept {
  return std::aligned_alloc(a, (n + a - 1) / a * a);
}
inline void rawFree(void* p) noexcept {
  std::free(p);
}
}  // namespace
#endif

namespace walker::test {
bool countsMalloc() noexcept {
  return WALKER_COUNT_MALLOC != 0;
}
}  // namespace walker::test

// operator new of every form counts once and allocates through the raw allocator, so a counted
// malloc underneath does not count it twice.
void* operator new(std::size_t n) {
  note();
  if (void* p = rawAlloc(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  note();
  if (void* p = rawAlloc(n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return rawAlloc(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return rawAlloc(n);
}
void* operator new(std::size_t n, std::align_val_t a) {
  note();
  if (void* p = rawAlignedAlloc(n, static_cast<std::size_t>(a))) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) {
  note();
  if (void* p = rawAlignedAlloc(n, static_cast<std::size_t>(a))) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  rawFree(p);
}
void operator delete[](void* p) noexcept {
  rawFree(p);
}
void operator delete(void* p, std::size_t) noexcept {
  rawFree(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  rawFree(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  rawFree(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  rawFree(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  rawFree(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  rawFree(p);
}
