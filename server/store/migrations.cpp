#include "server/store/migrations.hpp"

#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace paxsense::embedded {
std::vector<std::pair<std::string_view, std::string_view>> migration_files();
}

namespace paxsense::server {
namespace {
int number_of(std::string_view file) {
  int n = 0;
  std::size_t i = 0;
  for (; i < file.size() && file[i] >= '0' && file[i] <= '9'; ++i) n = n * 10 + (file[i] - '0');
  if (i == 0 || i >= file.size() || file[i] != '_') throw std::logic_error("migration file name must be NNNN_name.sql");
  return n;
}
}  // namespace

int latest_schema_version() {
  int v = 0;
  for (auto& [file, sql] : embedded::migration_files()) v = std::max(v, number_of(file));
  return v;
}

int apply_migrations(db::Database& db) {
  const auto current = static_cast<int>(db::pragma_int(db, "user_version"));
  const int latest = latest_schema_version();
  if (current > latest)
    throw std::runtime_error("database '" + db.path() + "' has schema version " + std::to_string(current) +
                             ", newer than this server's " + std::to_string(latest) + "; refusing to open it");
  if (current == latest) return current;
  db::Transaction tx(db);
  int expect = current + 1;
  for (auto& [file, sql] : embedded::migration_files()) {
    const int n = number_of(file);
    if (n <= current) continue;
    if (n != expect) throw std::logic_error("migrations are not numbered consecutively at " + std::string(file));
    db.exec(std::string(sql));
    db.exec("PRAGMA user_version=" + std::to_string(n));
    ++expect;
  }
  tx.commit();
  return latest;
}

}  // namespace paxsense::server
