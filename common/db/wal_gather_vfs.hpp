#pragma once
// A SQLite VFS over the default one that gathers a transaction's WAL frames into one write.
//
// SQLite writes each WAL frame as two calls (its 24-byte header, then the page), so a commit of
// 20 pages costs 40 pwrite system calls — on this project's 2-core VM the largest single item of
// the store's CPU (docs/performance.md). Through this VFS, writes to a WAL file that continue the
// previous one are kept in a buffer (120 KiB) and written with one call when the run breaks: on a
// write elsewhere in the file, on any read, size query, truncation, sync or close, or when the
// buffer is full. Every other file, and every other call, goes straight to the default VFS.
//
// Contract, and why nothing committed is lost: SQLite counts a WAL commit as durable when xSync
// on the WAL returns, and with synchronous=FULL it syncs the WAL before it publishes the commit
// in the WAL index (where other connections look). The buffer is written before every sync, so
// what SQLite acknowledges is on disk, and what another connection can see is in the file. With
// synchronous=NORMAL a commit is published without a sync, so another connection could read a
// frame still in the buffer: use this VFS only for connections with synchronous=FULL (db::
// OpenOptions::gather_wal_writes checks). A write error surfaces on the call that flushes.

namespace paxsense::db {

// Registers the VFS (once; thread-safe) and returns its name for sqlite3_open_v2.
const char* wal_gather_vfs();

// Write calls the gathering VFS made to WAL files, and the writes they carried, since start (for
// tests and benchmarks).
struct WalGatherStats {
  long long calls = 0, writes = 0;
};
WalGatherStats wal_gather_stats();

}  // namespace paxsense::db
