#include "common/db/wal_gather_vfs.hpp"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include <sqlite3.h>

namespace paxsense::db {
namespace {

// Below 128 KiB: the unix VFS writes at most 0x1ffff bytes per call (os_unix.c seekAndWrite
// masks the length to 17 bits and reports SQLITE_FULL for the rest). 29 frames of 4 KiB pages.
constexpr int kBufferBytes = 120 * 1024;

sqlite3_vfs* g_real = nullptr;
sqlite3_vfs g_vfs;
std::atomic<long long> g_calls{0}, g_writes{0};

// A WAL file: the default VFS's file (real, in the same allocation, after this struct) and the
// run of writes not yet written: len bytes for offsets [off, off + len).
struct GatherFile {
  sqlite3_file base;
  sqlite3_file* real;
  char* buf;
  sqlite3_int64 off;
  int len;
  int pending;  // writes gathered in buf
};

GatherFile* gf(sqlite3_file* f) { return reinterpret_cast<GatherFile*>(f); }

int flush(GatherFile* f) {
  if (f->len == 0) return SQLITE_OK;
  const int rc = f->real->pMethods->xWrite(f->real, f->buf, f->len, f->off);
  g_calls.fetch_add(1, std::memory_order_relaxed);
  g_writes.fetch_add(f->pending, std::memory_order_relaxed);
  f->len = 0;
  f->pending = 0;
  return rc;
}

int x_close(sqlite3_file* p) {
  GatherFile* f = gf(p);
  const int rc = flush(f);
  const int rc2 = f->real->pMethods ? f->real->pMethods->xClose(f->real) : SQLITE_OK;
  std::free(f->buf);
  f->buf = nullptr;
  return rc != SQLITE_OK ? rc : rc2;
}
int x_read(sqlite3_file* p, void* out, int n, sqlite3_int64 off) {
  GatherFile* f = gf(p);
  if (const int rc = flush(f); rc != SQLITE_OK) return rc;
  return f->real->pMethods->xRead(f->real, out, n, off);
}
int x_write(sqlite3_file* p, const void* data, int n, sqlite3_int64 off) {
  GatherFile* f = gf(p);
  if (f->len > 0 && off == f->off + f->len && f->len + n <= kBufferBytes) {
    std::memcpy(f->buf + f->len, data, static_cast<std::size_t>(n));
    f->len += n;
    ++f->pending;
    return SQLITE_OK;
  }
  if (const int rc = flush(f); rc != SQLITE_OK) return rc;
  if (n >= kBufferBytes) {
    g_calls.fetch_add(1, std::memory_order_relaxed);
    g_writes.fetch_add(1, std::memory_order_relaxed);
    return f->real->pMethods->xWrite(f->real, data, n, off);
  }
  if (!f->buf && !(f->buf = static_cast<char*>(std::malloc(kBufferBytes)))) return SQLITE_NOMEM;
  std::memcpy(f->buf, data, static_cast<std::size_t>(n));
  f->off = off;
  f->len = n;
  f->pending = 1;
  return SQLITE_OK;
}
int x_truncate(sqlite3_file* p, sqlite3_int64 size) {
  GatherFile* f = gf(p);
  if (const int rc = flush(f); rc != SQLITE_OK) return rc;
  return f->real->pMethods->xTruncate(f->real, size);
}
int x_sync(sqlite3_file* p, int flags) {
  GatherFile* f = gf(p);
  if (const int rc = flush(f); rc != SQLITE_OK) return rc;
  return f->real->pMethods->xSync(f->real, flags);
}
int x_file_size(sqlite3_file* p, sqlite3_int64* size) {
  GatherFile* f = gf(p);
  if (const int rc = flush(f); rc != SQLITE_OK) return rc;
  return f->real->pMethods->xFileSize(f->real, size);
}
int x_lock(sqlite3_file* p, int l) { return gf(p)->real->pMethods->xLock(gf(p)->real, l); }
int x_unlock(sqlite3_file* p, int l) { return gf(p)->real->pMethods->xUnlock(gf(p)->real, l); }
int x_check_reserved(sqlite3_file* p, int* r) { return gf(p)->real->pMethods->xCheckReservedLock(gf(p)->real, r); }
int x_file_control(sqlite3_file* p, int op, void* arg) {
  GatherFile* f = gf(p);
  if (const int rc = flush(f); rc != SQLITE_OK) return rc;
  return f->real->pMethods->xFileControl(f->real, op, arg);
}
int x_sector_size(sqlite3_file* p) { return gf(p)->real->pMethods->xSectorSize(gf(p)->real); }
int x_device_characteristics(sqlite3_file* p) { return gf(p)->real->pMethods->xDeviceCharacteristics(gf(p)->real); }
// Shared memory and memory mapping belong to the database file, never to a WAL file; forwarded
// for completeness.
int x_shm_map(sqlite3_file* p, int pg, int sz, int e, void volatile** out) {
  return gf(p)->real->pMethods->xShmMap(gf(p)->real, pg, sz, e, out);
}
int x_shm_lock(sqlite3_file* p, int off, int n, int flags) { return gf(p)->real->pMethods->xShmLock(gf(p)->real, off, n, flags); }
void x_shm_barrier(sqlite3_file* p) { gf(p)->real->pMethods->xShmBarrier(gf(p)->real); }
int x_shm_unmap(sqlite3_file* p, int del) { return gf(p)->real->pMethods->xShmUnmap(gf(p)->real, del); }
int x_fetch(sqlite3_file* p, sqlite3_int64 off, int n, void** pp) {
  GatherFile* f = gf(p);
  if (const int rc = flush(f); rc != SQLITE_OK) return rc;
  return f->real->pMethods->xFetch(f->real, off, n, pp);
}
int x_unfetch(sqlite3_file* p, sqlite3_int64 off, void* ptr) { return gf(p)->real->pMethods->xUnfetch(gf(p)->real, off, ptr); }

const sqlite3_io_methods kMethods = {3,           x_close,          x_read,         x_write,          x_truncate,         x_sync,
                                     x_file_size, x_lock,           x_unlock,       x_check_reserved, x_file_control,     x_sector_size,
                                     x_device_characteristics,      x_shm_map,      x_shm_lock,       x_shm_barrier,      x_shm_unmap,
                                     x_fetch,     x_unfetch};

int x_open(sqlite3_vfs*, sqlite3_filename name, sqlite3_file* p, int flags, int* out_flags) {
  if (!(flags & SQLITE_OPEN_WAL)) return g_real->xOpen(g_real, name, p, flags, out_flags);  // p is large enough
  GatherFile* f = gf(p);
  f->real = reinterpret_cast<sqlite3_file*>(f + 1);
  f->buf = nullptr;
  f->off = 0;
  f->len = 0;
  f->pending = 0;
  f->base.pMethods = nullptr;
  const int rc = g_real->xOpen(g_real, name, f->real, flags, out_flags);
  if (f->real->pMethods) f->base.pMethods = &kMethods;  // SQLite calls xClose only when pMethods is set
  return rc;
}

}  // namespace

const char* wal_gather_vfs() {
  static std::once_flag once;
  std::call_once(once, [] {
    g_real = sqlite3_vfs_find(nullptr);
    g_vfs = *g_real;
    g_vfs.zName = "paxsense-wal-gather";
    g_vfs.szOsFile = static_cast<int>(sizeof(GatherFile)) + g_real->szOsFile;
    g_vfs.xOpen = x_open;
    g_vfs.pNext = nullptr;
    sqlite3_vfs_register(&g_vfs, 0);
  });
  return g_vfs.zName;
}

WalGatherStats wal_gather_stats() { return {g_calls.load(), g_writes.load()}; }

}  // namespace paxsense::db
