// The fleet's rows in the store: trains (their cars in order) and lines (their trains).
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/util/time.hpp"
#include "server/store/read_lease.hpp"
#include "server/store/store.hpp"

namespace paxsense::server {

namespace {

// Every row whose id ids_sql lists, in its order, each read by load(d, id) (a train or a line
// with its members); an id whose row load no longer finds is left out.
template <class Row, class Load>
std::vector<Row> load_each(db::Database& d, const char* ids_sql, Load load) {
  std::vector<std::string> ids;
  {
    db::Statement s(d, ids_sql);
    while (s.step()) ids.push_back(s.text(0));
  }
  std::vector<Row> out;
  for (const auto& id : ids)
    if (auto r = load(d, id)) out.push_back(std::move(*r));
  return out;
}

}  // namespace

TrainRow Store::put_train(const std::string& train_id, const std::vector<std::string>& cars) {
  for (std::size_t i = 0; i < cars.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (cars[i] == cars[j]) throw Invalid("car '" + cars[i] + "' is listed twice");
  std::lock_guard l(write_mu_);
  db::Transaction tx(*writer_);
  TrainRow t{train_id, cars, utc_now_ms()};
  db::Statement up(*writer_, "INSERT INTO trains(train_id, updated_ms) VALUES (?, ?) ON CONFLICT(train_id) DO UPDATE SET updated_ms = excluded.updated_ms");
  up.bind(1, train_id).bind(2, t.updated_ms).run();
  db::Statement del(*writer_, "DELETE FROM train_cars WHERE train_id = ?");
  del.bind(1, train_id).run();
  for (std::size_t i = 0; i < cars.size(); ++i) {
    db::Statement chk(*writer_, "SELECT c.retired_ms, tc.train_id FROM cars c LEFT JOIN train_cars tc ON tc.car_id = c.car_id WHERE c.car_id = ?");
    chk.bind(1, cars[i]);
    if (!chk.step()) throw Invalid("car '" + cars[i] + "' does not exist");
    if (!chk.is_null(0)) throw Invalid("car '" + cars[i] + "' is retired");
    if (!chk.is_null(1)) throw Conflict("car '" + cars[i] + "' is already in train '" + chk.text(1) + "'");
    db::Statement ins(*writer_, "INSERT INTO train_cars(train_id, position, car_id) VALUES (?,?,?)");
    ins.bind(1, train_id).bind(2, static_cast<std::int64_t>(i + 1)).bind(3, cars[i]).run();
  }
  tx.commit();
  return t;
}

namespace {
std::optional<TrainRow> load_train(db::Database& d, const std::string& id) {
  db::Statement t(d, "SELECT updated_ms FROM trains WHERE train_id = ?");
  t.bind(1, id);
  if (!t.step()) return std::nullopt;
  TrainRow r{id, {}, t.int64(0)};
  db::Statement c(d, "SELECT car_id FROM train_cars WHERE train_id = ? ORDER BY position");
  c.bind(1, id);
  while (c.step()) r.cars.push_back(c.text(0));
  return r;
}
}  // namespace

std::optional<TrainRow> Store::train(const std::string& train_id) {
  auto lease = read();
  return load_train(*lease, train_id);
}

std::vector<TrainRow> Store::trains() {
  auto lease = read();
  return load_each<TrainRow>(*lease, "SELECT train_id FROM trains ORDER BY rowid", load_train);
}

void Store::delete_train(const std::string& train_id) {
  std::lock_guard l(write_mu_);
  db::Statement s(*writer_, "DELETE FROM trains WHERE train_id = ?");
  s.bind(1, train_id).run();
  if (writer_->changes() != 1) throw NotFound("no train '" + train_id + "'");
}

Store::LineRow Store::put_line(const std::string& line_id, const std::string& name, const std::vector<std::string>& trains) {
  for (std::size_t i = 0; i < trains.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (trains[i] == trains[j]) throw Invalid("train '" + trains[i] + "' is listed twice");
  std::lock_guard l(write_mu_);
  db::Transaction tx(*writer_);
  LineRow r{line_id, name, trains, utc_now_ms()};
  db::Statement up(*writer_, "INSERT INTO lines(line_id, name, updated_ms) VALUES (?,?,?) ON CONFLICT(line_id) DO UPDATE SET name = excluded.name, updated_ms = excluded.updated_ms");
  up.bind(1, line_id).bind(2, name).bind(3, r.updated_ms).run();
  db::Statement del(*writer_, "DELETE FROM line_trains WHERE line_id = ?");
  del.bind(1, line_id).run();
  for (const auto& t : trains) {
    db::Statement chk(*writer_, "SELECT lt.line_id FROM trains tr LEFT JOIN line_trains lt ON lt.train_id = tr.train_id WHERE tr.train_id = ?");
    chk.bind(1, t);
    if (!chk.step()) throw Invalid("train '" + t + "' does not exist");
    if (!chk.is_null(0)) throw Conflict("train '" + t + "' is already on line '" + chk.text(0) + "'");
    db::Statement ins(*writer_, "INSERT INTO line_trains(line_id, train_id) VALUES (?, ?)");
    ins.bind(1, line_id).bind(2, t).run();
  }
  tx.commit();
  return r;
}

namespace {
std::optional<Store::LineRow> load_line(db::Database& d, const std::string& id) {
  db::Statement s(d, "SELECT name, updated_ms FROM lines WHERE line_id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  Store::LineRow r{id, s.text(0), {}, s.int64(1)};
  db::Statement t(d, "SELECT train_id FROM line_trains WHERE line_id = ? ORDER BY rowid");
  t.bind(1, id);
  while (t.step()) r.trains.push_back(t.text(0));
  return r;
}
}  // namespace

std::optional<Store::LineRow> Store::line(const std::string& line_id) {
  auto lease = read();
  return load_line(*lease, line_id);
}

std::vector<Store::LineRow> Store::lines() {
  auto lease = read();
  return load_each<LineRow>(*lease, "SELECT line_id FROM lines ORDER BY line_id", load_line);
}

std::optional<std::string> Store::line_of_train(const std::string& train_id) {
  auto lease = read();
  db::Statement s(*lease, "SELECT line_id FROM line_trains WHERE train_id = ?");
  s.bind(1, train_id);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

}  // namespace paxsense::server
