#include "reports/history.hpp"
#include "reports/html_report.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <stdexcept>

#include "io/input_error.hpp"
#include "io/json_text.hpp"
#include "metrics/confidence.hpp"

extern char** environ;

namespace unihm {

namespace {
using json = nlohmann::ordered_json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kApplication = "unihm-eval history";

// ---------------------------------------------------------------- SQLite helpers
[[noreturn]] void sqlite_fail(sqlite3* db, const std::string& path, int rc, const std::string& what) {
  const std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  if ((rc & 0xff) == SQLITE_NOTADB || (rc & 0xff) == SQLITE_CORRUPT)
    throw InputError(path, "", "not a history database (SQLite: " + msg + ")");
  // The database is the user's file: whatever SQLite refuses in it (a foreign schema, a format this
  // SQLite cannot read, a read-only or full disk) is bad input, named with the statement that met it.
  throw InputError(path, "", fmt::format("unusable history database: SQLite error during {}: {}", what, msg));
}

class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& path, const char* sql) : db_(db), path_(path) {
    const int rc = sqlite3_prepare_v2(db, sql, -1, &st_, nullptr);
    if (rc != SQLITE_OK) sqlite_fail(db, path, rc, sql);
  }
  Stmt(const Stmt&) = delete;
  ~Stmt() { sqlite3_finalize(st_); }
  Stmt& bind(int i, const std::string& s) {
    check(sqlite3_bind_text(st_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Stmt& bind(int i, std::int64_t v) {
    check(sqlite3_bind_int64(st_, i, v));
    return *this;
  }
  Stmt& bind_real(int i, double v) {  // NaN -> NULL
    check(std::isfinite(v) || std::isinf(v) ? sqlite3_bind_double(st_, i, v) : sqlite3_bind_null(st_, i));
    return *this;
  }
  Stmt& bind_null(int i) {
    check(sqlite3_bind_null(st_, i));
    return *this;
  }
  bool step() {  // true: a row is ready
    const int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    sqlite_fail(db_, path_, rc, sqlite3_sql(st_));
  }
  void run() {
    step();
    reset();
  }
  void reset() {
    sqlite3_reset(st_);
    sqlite3_clear_bindings(st_);
  }
  std::int64_t i64(int c) const { return sqlite3_column_int64(st_, c); }
  double real(int c) const {
    return sqlite3_column_type(st_, c) == SQLITE_NULL ? kNaN : sqlite3_column_double(st_, c);
  }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(st_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(st_, c)))
             : std::string();
  }
  bool is_null(int c) const { return sqlite3_column_type(st_, c) == SQLITE_NULL; }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) sqlite_fail(db_, path_, rc, "bind");
  }
  sqlite3* db_;
  const std::string& path_;
  sqlite3_stmt* st_ = nullptr;
};

void exec(sqlite3* db, const std::string& path, const char* sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    sqlite3_free(err);
    sqlite_fail(db, path, rc, sql);
  }
}

// BEGIN IMMEDIATE ... COMMIT; rolls back unless commit() was reached.
class Transaction {
 public:
  Transaction(sqlite3* db, const std::string& path) : db_(db), path_(path) { exec(db, path, "BEGIN IMMEDIATE"); }
  void commit() {
    exec(db_, path_, "COMMIT");
    done_ = true;
  }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }

 private:
  sqlite3* db_;
  const std::string& path_;
  bool done_ = false;
};

constexpr const char* kSchema = R"sql(
CREATE TABLE schema_version(
  version INTEGER NOT NULL,
  application TEXT NOT NULL);
CREATE TABLE runs(
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  "commit" TEXT NOT NULL,
  added_utc TEXT NOT NULL,
  dataset TEXT,
  tool_version TEXT,
  results_sha256 TEXT NOT NULL,
  protocol TEXT NOT NULL,
  n_rows INTEGER NOT NULL,
  UNIQUE("commit", results_sha256));
CREATE TABLE rows(
  id INTEGER PRIMARY KEY,
  run INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  model TEXT NOT NULL,
  ground_truth INTEGER NOT NULL CHECK (ground_truth IN (0, 1)),
  UNIQUE(run, position));
CREATE TABLE row_metrics(
  row INTEGER NOT NULL REFERENCES rows(id) ON DELETE CASCADE,
  metric TEXT NOT NULL,
  direction TEXT NOT NULL CHECK (direction IN ('lower', 'higher', 'closer_to_gt')),
  unit TEXT NOT NULL,
  mean REAL,
  ci95 REAL,
  replications INTEGER NOT NULL,
  PRIMARY KEY(row, metric));
CREATE TABLE "values"(
  row INTEGER NOT NULL,
  metric TEXT NOT NULL,
  replication INTEGER NOT NULL,
  value REAL,
  PRIMARY KEY(row, metric, replication),
  FOREIGN KEY(row, metric) REFERENCES row_metrics(row, metric) ON DELETE CASCADE);
CREATE INDEX rows_by_run ON rows(run);
)sql";

// Every table and column the queries use, so a foreign or damaged schema is named at open.
void check_tables(sqlite3* db, const std::string& path) {
  static const std::pair<const char*, std::vector<const char*>> kTables[] = {
      {"runs", {"id", "commit", "added_utc", "dataset", "tool_version", "results_sha256", "protocol", "n_rows"}},
      {"rows", {"id", "run", "position", "model", "ground_truth"}},
      {"row_metrics", {"row", "metric", "direction", "unit", "mean", "ci95", "replications"}},
      {"values", {"row", "metric", "replication", "value"}}};
  for (const auto& [table, columns] : kTables) {
    std::set<std::string> have;
    Stmt st(db, path, "SELECT name FROM pragma_table_info(?1)");
    st.bind(1, std::string(table));
    while (st.step()) have.insert(st.text(0));
    if (have.empty()) throw InputError(path, table, "table missing: not a unihm-eval history, or a damaged one");
    for (const char* c : columns)
      if (!have.count(c))
        throw InputError(path, fmt::format("{}.{}", table, c), "column missing: not a unihm-eval history schema");
  }
}

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string short_sha(const std::string& commit) { return commit.substr(0, 7); }

std::string direction_words(const std::string& d) {
  if (d == "lower") return "lower is better";
  if (d == "higher") return "higher is better";
  return "closer to the ground truth is better";
}

double json_number(const json& v) { return v.is_null() ? kNaN : v.get<double>(); }

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "none" : out;
}

std::string fmt_num(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : std::string("n/a"); }

// ---------------------------------------------------------------- SHA-256 (FIPS 180-4)
constexpr std::array<std::uint32_t, 64> kK = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

inline std::uint32_t rotr(std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }
}  // namespace

std::string sha256_hex(const std::string& bytes) {
  std::array<std::uint32_t, 8> h = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                    0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  std::string msg = bytes;
  const std::uint64_t bits = static_cast<std::uint64_t>(bytes.size()) * 8;
  msg += static_cast<char>(0x80);
  while (msg.size() % 64 != 56) msg += '\0';
  for (int i = 7; i >= 0; --i) msg += static_cast<char>((bits >> (8 * i)) & 0xff);
  for (std::size_t off = 0; off < msg.size(); off += 64) {
    std::uint32_t w[64];
    for (int i = 0; i < 16; ++i)
      w[i] = (std::uint32_t(std::uint8_t(msg[off + 4 * i])) << 24) |
             (std::uint32_t(std::uint8_t(msg[off + 4 * i + 1])) << 16) |
             (std::uint32_t(std::uint8_t(msg[off + 4 * i + 2])) << 8) | std::uint32_t(std::uint8_t(msg[off + 4 * i + 3]));
    for (int i = 16; i < 64; ++i) {
      const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    std::uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int i = 0; i < 64; ++i) {
      const std::uint32_t S1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
      const std::uint32_t ch = (e & f) ^ (~e & g);
      const std::uint32_t t1 = hh + S1 + ch + kK[i] + w[i];
      const std::uint32_t S0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
      const std::uint32_t mj = (a & b) ^ (a & c) ^ (b & c);
      const std::uint32_t t2 = S0 + mj;
      hh = g; g = f; f = e; e = d + t1; d = c; c = b; b = a; a = t1 + t2;
    }
    h[0] += a; h[1] += b; h[2] += c; h[3] += d; h[4] += e; h[5] += f; h[6] += g; h[7] += hh;
  }
  std::string out;
  for (auto v : h) out += fmt::format("{:08x}", v);
  return out;
}

std::optional<std::string> git_resolve_commit(const std::string& rev, const std::string& cwd) {
  if (rev.empty() || rev[0] == '-') return std::nullopt;  // never let a revision pass for an option
  std::vector<std::string> args = {"git"};
  if (!cwd.empty()) args.insert(args.end(), {"-C", cwd});
  args.insert(args.end(), {"rev-parse", "--verify", "--quiet", rev + "^{commit}"});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  int fds[2];
  if (pipe(fds) != 0) return std::nullopt;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  posix_spawn_file_actions_addclose(&fa, fds[1]);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "git", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    return std::nullopt;
  }
  std::string out;
  char buf[256];
  for (;;) {
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n > 0) out.append(buf, static_cast<std::size_t>(n));
    else if (n == 0 || errno != EINTR) break;
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return std::nullopt;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r' || out.back() == ' ')) out.pop_back();
  if (out.empty()) return std::nullopt;
  return out;
}

// ---------------------------------------------------------------- open
History::History(std::string path, sqlite3* db) : path_(std::move(path)), db_(db) {}
History::History(History&& o) noexcept : path_(std::move(o.path_)), db_(o.db_) { o.db_ = nullptr; }
History& History::operator=(History&& o) noexcept {
  if (this != &o) {
    if (db_) sqlite3_close(db_);
    path_ = std::move(o.path_);
    db_ = o.db_;
    o.db_ = nullptr;
  }
  return *this;
}
History::~History() {
  if (db_) sqlite3_close(db_);
}

History History::open(const std::string& path, bool create) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool exists = fs::exists(path, ec);
  if (!exists && !create) throw InputError(path, "", "no such history database");
  if (exists && fs::is_directory(path, ec)) throw InputError(path, "", "is a directory, not a history database");
  sqlite3* raw = nullptr;
  const int flags = SQLITE_OPEN_READWRITE | (create ? SQLITE_OPEN_CREATE : 0);
  const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = raw ? sqlite3_errmsg(raw) : sqlite3_errstr(rc);
    sqlite3_close(raw);
    throw InputError(path, "", "cannot open the history database: " + msg);
  }
  History h(path, raw);
  sqlite3_extended_result_codes(raw, 1);
  sqlite3_busy_timeout(raw, 10000);
  // The first read of the schema is where SQLite notices a file that is not a database.
  std::int64_t objects = 0, has_version = 0;
  {
    Stmt st(raw, h.path_,
            "SELECT count(*), coalesce(sum(type = 'table' AND name = 'schema_version'), 0) FROM sqlite_master");
    st.step();
    objects = st.i64(0);
    has_version = st.i64(1);
  }
  if (objects == 0) {
    if (!create) throw InputError(path, "", "is empty, not a history database");
    exec(raw, h.path_, "PRAGMA journal_mode = WAL");
    exec(raw, h.path_, "PRAGMA synchronous = FULL");
    exec(raw, h.path_, "PRAGMA foreign_keys = ON");
    Transaction tx(raw, h.path_);
    exec(raw, h.path_, kSchema);
    Stmt ins(raw, h.path_, "INSERT INTO schema_version(version, application) VALUES (?1, ?2)");
    ins.bind(1, std::int64_t{kHistorySchemaVersion}).bind(2, std::string(kApplication)).run();
    tx.commit();
    return h;
  }
  if (!has_version)
    throw InputError(path, "", "an SQLite database, but not a unihm-eval history (it has no schema_version table)");
  std::int64_t version = 0;
  std::string app;
  {
    Stmt st(raw, h.path_, "SELECT version, application FROM schema_version LIMIT 1");
    if (!st.step()) throw InputError(path, "schema_version", "empty: not a unihm-eval history");
    version = st.i64(0);
    app = st.text(1);
  }
  if (app != kApplication)
    throw InputError(path, "schema_version", "belongs to '" + app + "', not a unihm-eval history");
  if (version > kHistorySchemaVersion)
    throw InputError(path, "schema_version",
                     fmt::format("history schema version {} is newer than this tool's ({}): update unihm-eval",
                                 version, kHistorySchemaVersion));
  if (version < 1) throw InputError(path, "schema_version", fmt::format("unknown schema version {}", version));
  check_tables(raw, h.path_);
  exec(raw, h.path_, "PRAGMA journal_mode = WAL");
  exec(raw, h.path_, "PRAGMA synchronous = FULL");
  exec(raw, h.path_, "PRAGMA foreign_keys = ON");
  return h;
}

// ---------------------------------------------------------------- add
void History::validate_results(const json& r, const std::string& src, const std::string& only_model) {
  if (!r.is_object()) throw InputError(src, "", "not a results JSON object");
  if (!r.contains("format")) throw InputError(src, "format", "missing: not a unihm-eval results file");
  if (!r["format"].is_string() || r["format"].get<std::string>() != "unihm-eval results")
    throw InputError(src, "format", "is " + r["format"].dump() + ", expected \"unihm-eval results\"");
  if (!r.contains("format_version") || !r["format_version"].is_number_integer())
    throw InputError(src, "format_version", "missing or not an integer");
  if (r["format_version"].get<std::int64_t>() < 1 || r["format_version"].get<std::int64_t>() > 2)
    throw InputError(src, "format_version",
                     fmt::format("version {} is not supported (this tool reads versions 1 and 2)",
                                 r["format_version"].get<std::int64_t>()));
  for (const char* key : {"dataset", "commit", "tool_version"})
    if (r.contains(key) && !r[key].is_null() && !r[key].is_string())
      throw InputError(src, key, "must be a string or null");
  if (!r.contains("protocol") || !r["protocol"].is_object()) throw InputError(src, "protocol", "missing or not an object");
  if (!r.contains("rows") || !r["rows"].is_array()) throw InputError(src, "rows", "missing or not an array");
  if (r["rows"].empty()) throw InputError(src, "rows", "empty: no model was scored");
  for (std::size_t i = 0; i < r["rows"].size(); ++i) {
    const json& row = r["rows"][i];
    const std::string where = fmt::format("rows[{}]", i);
    if (!row.is_object()) throw InputError(src, where, "not an object");
    if (!row.contains("model") || !row["model"].is_string() || row["model"].get<std::string>().empty())
      throw InputError(src, where + ".model", "missing or not a non-empty string");
    if (!row.contains("ground_truth") || !row["ground_truth"].is_boolean())
      throw InputError(src, where + ".ground_truth", "missing or not true/false");
    if (!row.contains("metrics") || !row["metrics"].is_object())
      throw InputError(src, where + ".metrics", "missing or not an object");
    for (const auto& [name, m] : row["metrics"].items()) {
      const std::string mw = where + ".metrics." + name;
      if (!m.is_object()) throw InputError(src, mw, "not an object");
      for (const char* key : {"direction", "unit", "values", "mean", "ci95"})
        if (!m.contains(key)) throw InputError(src, mw + "." + key, "missing");
      const json& d = m["direction"];
      if (!d.is_string() || (d != "lower" && d != "higher" && d != "closer_to_gt"))
        throw InputError(src, mw + ".direction", "is " + d.dump() + ", expected lower, higher or closer_to_gt");
      if (!m["unit"].is_string()) throw InputError(src, mw + ".unit", "not a string");
      if (!m["values"].is_array()) throw InputError(src, mw + ".values", "not an array");
      for (std::size_t k = 0; k < m["values"].size(); ++k)
        if (!m["values"][k].is_number() && !m["values"][k].is_null())
          throw InputError(src, fmt::format("{}.values[{}]", mw, k), "not a number");
      for (const char* key : {"mean", "ci95"})
        if (!m[key].is_number() && !m[key].is_null()) throw InputError(src, mw + "." + key, "not a number");
    }
  }
  if (!only_model.empty()) {
    bool found = false;
    std::vector<std::string> names;
    for (const auto& row : r["rows"]) {
      if (row["ground_truth"].get<bool>()) continue;
      names.push_back(row["model"].get<std::string>());
      found = found || names.back() == only_model;
    }
    if (!found)
      throw InputError(src, "--model", "no row '" + only_model + "' (rows: " + join(names) + ")");
  }
}

std::int64_t History::add(const json& results, const std::string& commit, const std::string& source,
                          const std::string& only_model, std::string results_sha256) {
  validate_results(results, source, only_model);
  if (commit.empty()) throw InputError(source, "commit", "no commit: the results name none and none was given");
  if (results_sha256.empty()) results_sha256 = sha256_hex(results.dump());
  auto opt_text = [&](const char* key) -> std::string {
    return results.contains(key) && results[key].is_string() ? results[key].get<std::string>() : std::string();
  };

  Transaction tx(db_, path_);
  {
    Stmt dup(db_, path_, "SELECT id FROM runs WHERE \"commit\" = ?1 AND results_sha256 = ?2");
    dup.bind(1, commit).bind(2, results_sha256);
    if (dup.step())
      throw InputError(source, "", fmt::format("already in {} as run {} of commit {}", path_, dup.i64(0), commit));
  }
  std::int64_t n_rows = 0;
  for (const auto& row : results["rows"])
    if (only_model.empty() || row["ground_truth"].get<bool>() || row["model"] == only_model) ++n_rows;

  Stmt ins_run(db_, path_,
               "INSERT INTO runs(\"commit\", added_utc, dataset, tool_version, results_sha256, protocol, n_rows) "
               "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  ins_run.bind(1, commit).bind(2, utc_now());
  const std::string dataset = opt_text("dataset"), tool = opt_text("tool_version");
  if (dataset.empty()) ins_run.bind_null(3); else ins_run.bind(3, dataset);
  if (tool.empty()) ins_run.bind_null(4); else ins_run.bind(4, tool);
  ins_run.bind(5, results_sha256).bind(6, results["protocol"].dump()).bind(7, n_rows).run();
  const std::int64_t run_id = sqlite3_last_insert_rowid(db_);

  Stmt ins_row(db_, path_, "INSERT INTO rows(run, position, model, ground_truth) VALUES (?1, ?2, ?3, ?4)");
  Stmt ins_metric(db_, path_,
                  "INSERT INTO row_metrics(row, metric, direction, unit, mean, ci95, replications) "
                  "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  Stmt ins_value(db_, path_, "INSERT INTO \"values\"(row, metric, replication, value) VALUES (?1, ?2, ?3, ?4)");
  std::int64_t position = 0;
  for (const auto& row : results["rows"]) {
    const bool gt = row["ground_truth"].get<bool>();
    if (!only_model.empty() && !gt && row["model"] != only_model) continue;
    ins_row.bind(1, run_id).bind(2, position++).bind(3, row["model"].get<std::string>()).bind(4, std::int64_t{gt}).run();
    const std::int64_t row_id = sqlite3_last_insert_rowid(db_);
    for (const auto& [name, m] : row["metrics"].items()) {
      ins_metric.bind(1, row_id).bind(2, name).bind(3, m["direction"].get<std::string>())
          .bind(4, m["unit"].get<std::string>()).bind_real(5, json_number(m["mean"]))
          .bind_real(6, json_number(m["ci95"])).bind(7, static_cast<std::int64_t>(m["values"].size())).run();
      for (std::size_t k = 0; k < m["values"].size(); ++k)
        ins_value.bind(1, row_id).bind(2, name).bind(3, static_cast<std::int64_t>(k))
            .bind_real(4, json_number(m["values"][k])).run();
    }
  }
  tx.commit();
  return run_id;
}

// ---------------------------------------------------------------- queries
std::vector<HistoryRun> History::runs() const {
  std::vector<HistoryRun> out;
  Stmt st(db_, path_,
          "SELECT id, \"commit\", added_utc, dataset, tool_version, results_sha256, protocol FROM runs ORDER BY id");
  while (st.step()) {
    HistoryRun r;
    r.id = st.i64(0);
    r.commit = st.text(1);
    r.added_utc = st.text(2);
    r.dataset = st.text(3);
    r.tool_version = st.text(4);
    r.results_sha256 = st.text(5);
    const std::string protocol = st.text(6);  // too deep to copy safely: kept as a discarded value
    r.protocol = json_depth(protocol.data(), protocol.size()) > kMaxJsonDepth ? json(json::value_t::discarded)
                                                                              : json::parse(protocol, nullptr, false);
    out.push_back(std::move(r));
  }
  return out;
}

namespace {
struct RowMetric {
  bool found = false;
  std::string direction, unit;
  double mean = kNaN, ci95 = kNaN;
  std::vector<double> values;
};

std::int64_t newest_run(sqlite3* db, const std::string& path) {
  Stmt st(db, path, "SELECT max(id) FROM runs");
  st.step();
  if (st.is_null(0)) throw InputError(path, "", "the history has no runs yet (add one with `unihm-eval track add`)");
  return st.i64(0);
}

std::vector<std::string> run_models(sqlite3* db, const std::string& path, std::int64_t run) {
  std::vector<std::string> out;
  Stmt st(db, path, "SELECT model FROM rows WHERE run = ?1 AND ground_truth = 0 ORDER BY position");
  st.bind(1, run);
  while (st.step()) out.push_back(st.text(0));
  return out;
}

// The first row of `run` named `model` (gt: the first ground-truth row, whatever its name).
RowMetric row_metric(sqlite3* db, const std::string& path, std::int64_t run, const std::string& model, bool gt,
                     const std::string& metric) {
  RowMetric out;
  Stmt st(db, path,
          gt ? "SELECT m.row, m.direction, m.unit, m.mean, m.ci95 FROM rows w JOIN row_metrics m ON m.row = w.id "
               "WHERE w.run = ?1 AND w.ground_truth = 1 AND m.metric = ?2 ORDER BY w.position LIMIT 1"
             : "SELECT m.row, m.direction, m.unit, m.mean, m.ci95 FROM rows w JOIN row_metrics m ON m.row = w.id "
               "WHERE w.run = ?1 AND w.ground_truth = 0 AND m.metric = ?2 AND w.model = ?3 "
               "ORDER BY w.position LIMIT 1");
  st.bind(1, run).bind(2, metric);
  if (!gt) st.bind(3, model);
  if (!st.step()) return out;
  out.found = true;
  const std::int64_t row = st.i64(0);
  out.direction = st.text(1);
  out.unit = st.text(2);
  out.mean = st.real(3);
  out.ci95 = st.real(4);
  Stmt v(db, path, "SELECT value FROM \"values\" WHERE row = ?1 AND metric = ?2 ORDER BY replication");
  v.bind(1, row).bind(2, metric);
  while (v.step()) out.values.push_back(v.real(0));
  return out;
}

std::vector<std::string> row_metric_names(sqlite3* db, const std::string& path, std::int64_t run,
                                          const std::string& model) {
  std::vector<std::string> out;
  Stmt st(db, path,
          "SELECT m.metric FROM rows w JOIN row_metrics m ON m.row = w.id WHERE w.run = ?1 AND w.ground_truth = 0 "
          "AND w.model = ?2 AND w.position = (SELECT min(position) FROM rows WHERE run = ?1 AND ground_truth = 0 "
          "AND model = ?2) ORDER BY m.rowid");
  st.bind(1, run).bind(2, model);
  while (st.step()) out.push_back(st.text(0));
  return out;
}

std::string run_commit(sqlite3* db, const std::string& path, std::int64_t run) {
  Stmt st(db, path, "SELECT \"commit\" FROM runs WHERE id = ?1");
  st.bind(1, run);
  return st.step() ? st.text(0) : std::string();
}

// The compared quantity and its CI: the metric itself, or the distance to the run's ground truth.
ConfidenceInterval compared(sqlite3* db, const std::string& path, std::int64_t run, const RowMetric& m,
                            const std::string& metric, const std::string& model) {
  const std::string commit = short_sha(run_commit(db, path, run));
  if (!std::isfinite(m.mean))
    throw InputError(path, metric, fmt::format("run {} (commit {}) has no value of '{}' for model '{}'", run, commit,
                                               metric, model));
  if (!std::isfinite(m.ci95))
    throw InputError(path, metric,
                     fmt::format("run {} (commit {}) has no 95% interval of '{}' for model '{}' (one replication): a "
                                 "regression check needs runs scored with --replications 2 or more",
                                 run, commit, metric, model));
  if (m.direction != "closer_to_gt") return {m.mean, m.ci95};
  const RowMetric g = row_metric(db, path, run, "", true, metric);
  if (!g.found || !std::isfinite(g.mean))
    throw InputError(path, metric,
                     fmt::format("'{}' is closer-to-ground-truth, but run {} (commit {}) has no ground-truth value of it",
                                 metric, run, commit));
  bool paired = !m.values.empty() && m.values.size() == g.values.size();
  for (std::size_t i = 0; paired && i < m.values.size(); ++i)
    paired = std::isfinite(m.values[i]) && std::isfinite(g.values[i]);
  if (!paired) return {std::fabs(m.mean - g.mean), m.ci95};
  std::vector<double> d(m.values.size());
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = std::fabs(m.values[i] - g.values[i]);
  return confidence_interval(d);
}
}  // namespace

std::string History::default_model() const {
  const std::int64_t run = newest_run(db_, path_);
  const auto models = run_models(db_, path_, run);
  if (models.empty())
    throw InputError(path_, "--model", fmt::format("the newest run {} has only ground-truth rows", run));
  return models.front();
}

std::string History::resolve_model(const std::string& model) const { return model.empty() ? default_model() : model; }

HistorySeries History::series(const std::string& metric, const std::string& model_in) const {
  const std::string model = resolve_model(model_in);
  HistorySeries s;
  s.metric = metric;
  s.model = model;
  Stmt st(db_, path_,
          "SELECT DISTINCT r.id, r.\"commit\", r.added_utc FROM runs r JOIN rows w ON w.run = r.id "
          "JOIN row_metrics m ON m.row = w.id WHERE w.ground_truth = 0 AND w.model = ?1 AND m.metric = ?2 "
          "ORDER BY r.id");
  st.bind(1, model).bind(2, metric);
  while (st.step()) {
    HistoryPoint p;
    p.run = st.i64(0);
    p.commit = st.text(1);
    p.added_utc = st.text(2);
    const RowMetric m = row_metric(db_, path_, p.run, model, false, metric);
    p.mean = m.mean;
    p.ci95 = m.ci95;
    p.values = m.values;
    s.direction = m.direction;
    s.unit = m.unit;
    const RowMetric g = row_metric(db_, path_, p.run, "", true, metric);
    p.gt_mean = g.found ? g.mean : kNaN;
    s.points.push_back(std::move(p));
  }
  if (s.points.empty()) {
    const std::int64_t newest = newest_run(db_, path_);
    const auto models = run_models(db_, path_, newest);
    if (std::find(models.begin(), models.end(), model) == models.end())
      throw InputError(path_, "--model",
                       fmt::format("no run has metric '{}' for model '{}' (models in the newest run: {})", metric,
                                   model, join(models)));
    throw InputError(path_, "--metric",
                     fmt::format("no run has metric '{}' for model '{}' (its metrics in the newest run: {})", metric,
                                 model, join(row_metric_names(db_, path_, newest, model))));
  }
  return s;
}

CheckDecision History::check(const std::string& metric, const std::string& model_in, const std::string& against) const {
  const std::string model = resolve_model(model_in);
  const std::int64_t newest = newest_run(db_, path_);
  const std::string newest_commit = run_commit(db_, path_, newest);
  const auto models = run_models(db_, path_, newest);
  if (std::find(models.begin(), models.end(), model) == models.end())
    throw InputError(path_, "--model",
                     fmt::format("the newest run {} (commit {}) has no row '{}' (rows: {})", newest,
                                 short_sha(newest_commit), model, join(models)));
  const RowMetric now = row_metric(db_, path_, newest, model, false, metric);
  if (!now.found)
    throw InputError(path_, "--metric",
                     fmt::format("the newest run {} (commit {}) has no metric '{}' for '{}' (it has: {})", newest,
                                 short_sha(newest_commit), metric, model,
                                 join(row_metric_names(db_, path_, newest, model))));
  if (against.empty()) throw InputError(path_, "--against", "empty: give a commit or 'previous'");

  // Candidate earlier runs that have the model and metric, newest first.
  std::int64_t ref = 0;
  if (against == "previous") {
    Stmt st(db_, path_,
            "SELECT max(r.id) FROM runs r JOIN rows w ON w.run = r.id JOIN row_metrics m ON m.row = w.id "
            "WHERE r.id < ?1 AND w.ground_truth = 0 AND w.model = ?2 AND m.metric = ?3");
    st.bind(1, newest).bind(2, model).bind(3, metric);
    st.step();
    if (st.is_null(0))
      throw InputError(path_, "--against",
                       fmt::format("'previous': no run before the newest ({}) has metric '{}' for '{}'", newest,
                                   metric, model));
    ref = st.i64(0);
  } else {
    std::vector<std::string> commits;
    {
      Stmt st(db_, path_,
              "SELECT \"commit\" FROM runs WHERE substr(\"commit\", 1, length(?1)) = ?1 "
              "GROUP BY \"commit\" ORDER BY min(id)");
      st.bind(1, against);
      while (st.step()) commits.push_back(st.text(0));
    }
    if (commits.empty()) {
      std::vector<std::string> known;
      Stmt st(db_, path_, "SELECT \"commit\" FROM runs GROUP BY \"commit\" ORDER BY max(id) DESC LIMIT 8");
      while (st.step()) known.push_back(short_sha(st.text(0)));
      throw InputError(path_, "--against",
                       fmt::format("commit '{}' is not in the history (newest commits: {})", against, join(known)));
    }
    if (commits.size() > 1) {
      std::vector<std::string> shown;
      for (const auto& c : commits) shown.push_back(c);
      throw InputError(path_, "--against", fmt::format("'{}' is ambiguous: {}", against, join(shown)));
    }
    Stmt st(db_, path_,
            "SELECT max(r.id) FROM runs r JOIN rows w ON w.run = r.id JOIN row_metrics m ON m.row = w.id "
            "WHERE r.id < ?1 AND r.\"commit\" = ?2 AND w.ground_truth = 0 AND w.model = ?3 AND m.metric = ?4");
    st.bind(1, newest).bind(2, commits.front()).bind(3, model).bind(4, metric);
    st.step();
    if (st.is_null(0)) {
      if (commits.front() == newest_commit) {
        Stmt older(db_, path_, "SELECT count(*) FROM runs WHERE id < ?1 AND \"commit\" = ?2");
        older.bind(1, newest).bind(2, commits.front());
        older.step();
        if (older.i64(0) == 0)
          throw InputError(path_, "--against",
                           fmt::format("commit {} is the newest run itself: nothing to compare (give an earlier "
                                       "commit or 'previous')",
                                       short_sha(commits.front())));
      }
      throw InputError(path_, "--against",
                       fmt::format("no run of commit {} has metric '{}' for model '{}'", short_sha(commits.front()),
                                   metric, model));
    }
    ref = st.i64(0);
  }
  const RowMetric then = row_metric(db_, path_, ref, model, false, metric);

  CheckDecision d;
  d.metric = metric;
  d.model = model;
  d.direction = now.direction;
  d.unit = now.unit;
  d.new_run = newest;
  d.ref_run = ref;
  d.new_commit = newest_commit;
  d.ref_commit = run_commit(db_, path_, ref);
  d.new_replications = static_cast<int>(now.values.size());
  d.ref_replications = static_cast<int>(then.values.size());
  const ConfidenceInterval a = compared(db_, path_, newest, now, metric, model);
  const ConfidenceInterval b = compared(db_, path_, ref, then, metric, model);
  d.new_mean = a.mean;
  d.new_ci95 = a.ci95;
  d.ref_mean = b.mean;
  d.ref_ci95 = b.ci95;
  d.threshold = a.ci95 + b.ci95;
  d.worse_by = d.direction == "higher" ? b.mean - a.mean : a.mean - b.mean;
  d.regression = d.worse_by > d.threshold;
  d.improvement = -d.worse_by > d.threshold;
  d.verdict = d.regression ? "regression" : d.improvement ? "improvement" : "no significant change";
  if (d.direction == "lower")
    d.rule = "lower is better: a regression is real when new_mean - ref_mean > ci95_new + ci95_ref "
             "(the 95% intervals do not overlap, in the bad direction)";
  else if (d.direction == "higher")
    d.rule = "higher is better: a regression is real when ref_mean - new_mean > ci95_new + ci95_ref "
             "(the 95% intervals do not overlap, in the bad direction)";
  else
    d.rule = "closer to the ground truth is better: on the distance d = |value - gt| per replication, a regression "
             "is real when d_new - d_ref > ci95_new + ci95_ref (the 95% intervals do not overlap, in the bad "
             "direction)";
  return d;
}

std::string format_check_decision(const CheckDecision& d) {
  const bool closer = d.direction == "closer_to_gt";
  const std::string what = closer ? "|" + d.metric + " - gt|" : d.metric;
  std::string s = fmt::format("track check: {} of '{}' ({})\n", d.metric, d.model, direction_words(d.direction));
  s += fmt::format("  new  run {:<4} commit {}  {} = {} +- {} ({} replications)\n", d.new_run, short_sha(d.new_commit),
                   what, fmt_num(d.new_mean), fmt_num(d.new_ci95), d.new_replications);
  s += fmt::format("  ref  run {:<4} commit {}  {} = {} +- {} ({} replications)\n", d.ref_run, short_sha(d.ref_commit),
                   what, fmt_num(d.ref_mean), fmt_num(d.ref_ci95), d.ref_replications);
  s += fmt::format("  difference new - ref = {:+.6g}; worse by {:+.6g} (positive = worse)\n", d.new_mean - d.ref_mean,
                   d.worse_by);
  s += fmt::format("  threshold ci95_new + ci95_ref = {}\n", fmt_num(d.threshold));
  s += "  rule: " + d.rule + "\n";
  if (d.regression)
    s += fmt::format("  decision: REGRESSION: worse by {:.6g} > {:.6g}\n", d.worse_by, d.threshold);
  else if (d.improvement)
    s += fmt::format("  decision: improvement: better by {:.6g} > {:.6g} (no regression)\n", -d.worse_by, d.threshold);
  else
    s += fmt::format("  decision: no significant change: |{:.6g}| <= {:.6g}, the intervals overlap (no regression)\n",
                     d.worse_by, d.threshold);
  return s;
}

// ---------------------------------------------------------------- plots
namespace {
double nice_step(double range) {
  if (!(range > 0)) return 1;
  const double raw = range / 5;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double f : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (raw <= f * mag) return f * mag;
  return 10 * mag;
}

// log_scale: the y axis in decades (every plotted value must be positive: InputError otherwise).
std::string svg_for(const HistorySeries& s, bool log_scale) {
  // The legend sits right of the plot area, so it never covers a point.
  const double W = 900, H = 400, L = 80, R = 250, T = 48, B = 92;
  const double pw = W - L - R, ph = H - T - B;
  const std::size_t n = s.points.size();
  const bool closer = s.direction == "closer_to_gt";
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : s.points) {
    if (std::isfinite(p.mean)) {
      const double c = std::isfinite(p.ci95) ? p.ci95 : 0;
      lo = std::min(lo, p.mean - c);
      hi = std::max(hi, p.mean + c);
    }
    if (closer && std::isfinite(p.gt_mean)) {
      lo = std::min(lo, p.gt_mean);
      hi = std::max(hi, p.gt_mean);
    }
  }
  if (!std::isfinite(lo)) lo = 0, hi = 1;
  if (hi - lo < 1e-12) {
    const double pad = std::max(std::fabs(lo) * 0.05, 1e-3);
    lo -= pad;
    hi += pad;
  }
  if (log_scale && !(lo > 0))
    throw InputError(s.metric, "--log-scale", fmt::format("a log scale needs positive values; the lowest is {}", lo));
  const double step = log_scale ? 1.0 : nice_step(hi - lo);
  if (log_scale) lo = std::log10(lo), hi = std::log10(hi);
  lo = std::floor(lo / step) * step;
  hi = std::ceil(hi / step) * step;
  if (hi - lo < step * 0.5) hi = lo + step;
  auto X = [&](std::size_t i) {  // inset so the end points do not sit on the frame
    return n == 1 ? L + pw / 2 : L + 24 + (pw - 48) * static_cast<double>(i) / static_cast<double>(n - 1);
  };
  auto axis_value = [&](double v) { return log_scale ? std::log10(std::max(v, 1e-300)) : v; };
  auto Y = [&](double v) { return T + (hi - axis_value(v)) / (hi - lo) * ph; };
  auto Yaxis = [&](double a) { return T + (hi - a) / (hi - lo) * ph; };  // a in axis units

  const std::string title = fmt::format("{} of {} over commits ({})", s.metric, s.model, direction_words(s.direction));
  std::string o = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"sans-serif\" font-size=\"12\" role=\"img\" class=\"unihm-history-plot\">\n",
      W, H);
  o += "<title>" + html_escape(title) + "</title>\n";
  o += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>\n", W, H);
  o += fmt::format("<text x=\"{}\" y=\"24\" font-size=\"15\" font-weight=\"bold\">{}</text>\n", L, html_escape(title));
  // y grid and ticks
  // Ticks by count, not by adding step to v: with hostile values v + step == v and the loop never ends.
  const double ticks = std::floor((hi - lo) / step + 1e-6);
  for (int k = 0; k <= (ticks >= 0 && ticks <= 100 ? static_cast<int>(ticks) : 0); ++k) {
    const double v = lo + k * step;
    const double y = Yaxis(v);
    const double shown = log_scale ? std::pow(10.0, v) : std::fabs(v) < step * 1e-9 ? 0.0 : v;
    o += fmt::format("<line x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" stroke=\"#e3e3e3\"/>\n", L, y, L + pw, y);
    o += fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" text-anchor=\"end\">{}</text>\n", L - 6, y + 4,
                     fmt::format("{:.4g}", shown));
  }
  o += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#888888\"/>\n", L, T, pw, ph);
  const std::string ylabel = (s.unit.empty() ? s.metric : s.metric + " (" + s.unit + ")") + (log_scale ? ", log scale" : "");
  o += fmt::format("<text transform=\"translate(18 {:.2f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n", T + ph / 2,
                   html_escape(ylabel));
  o += fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" text-anchor=\"middle\">commit (in the order added)</text>\n",
                   L + pw / 2, H - 8);
  // CI band over consecutive finite points
  std::vector<std::size_t> ok;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(s.points[i].mean)) ok.push_back(i);
  auto ci = [&](std::size_t i) { return std::isfinite(s.points[i].ci95) ? s.points[i].ci95 : 0.0; };
  if (ok.size() >= 2) {
    std::string pts;
    for (std::size_t i : ok) pts += fmt::format("{:.2f},{:.2f} ", X(i), Y(s.points[i].mean + ci(i)));
    for (auto it = ok.rbegin(); it != ok.rend(); ++it)
      pts += fmt::format("{:.2f},{:.2f} ", X(*it), Y(s.points[*it].mean - ci(*it)));
    pts.pop_back();
    o += "<polygon class=\"ci-band\" points=\"" + pts + "\" fill=\"#4a7fb5\" fill-opacity=\"0.2\" stroke=\"none\"/>\n";
  }
  if (closer) {
    std::string pts;
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite(s.points[i].gt_mean)) pts += fmt::format("{:.2f},{:.2f} ", X(i), Y(s.points[i].gt_mean));
    if (!pts.empty()) {
      pts.pop_back();
      o += "<polyline class=\"ground-truth\" points=\"" + pts +
           "\" fill=\"none\" stroke=\"#b5544a\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>\n";
    }
  }
  for (std::size_t i : ok)  // error bars: readable with a single point too
    o += fmt::format("<line class=\"ci-bar\" x1=\"{0:.2f}\" y1=\"{1:.2f}\" x2=\"{0:.2f}\" y2=\"{2:.2f}\" "
                     "stroke=\"#4a7fb5\" stroke-opacity=\"0.6\"/>\n",
                     X(i), Y(s.points[i].mean + ci(i)), Y(s.points[i].mean - ci(i)));
  if (!ok.empty()) {
    std::string pts;
    for (std::size_t i : ok) pts += fmt::format("{:.2f},{:.2f} ", X(i), Y(s.points[i].mean));
    pts.pop_back();
    o += "<polyline class=\"mean\" points=\"" + pts + "\" fill=\"none\" stroke=\"#1f4e79\" stroke-width=\"2\"/>\n";
  }
  for (std::size_t i : ok)
    o += fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"3.5\" fill=\"#1f4e79\"><title>{}</title></circle>\n", X(i),
                     Y(s.points[i].mean),
                     html_escape(fmt::format("run {} commit {}: {} = {} +- {} ({} replications)", s.points[i].run,
                                            short_sha(s.points[i].commit), s.metric, fmt_num(s.points[i].mean),
                                            fmt_num(s.points[i].ci95), s.points[i].values.size())));
  // commit labels (short sha), thinned so at most ~40 show
  const std::size_t every = std::max<std::size_t>(1, (n + 39) / 40);
  for (std::size_t i = 0; i < n; ++i) {
    if (i % every != 0 && i + 1 != n) continue;
    o += fmt::format(
        "<text class=\"commit\" x=\"{0:.2f}\" y=\"{1:.2f}\" text-anchor=\"end\" font-family=\"monospace\" "
        "transform=\"rotate(-40 {0:.2f} {1:.2f})\">{2}</text>\n",
        X(i), T + ph + 14, html_escape(short_sha(s.points[i].commit)));
  }
  // legend
  const double lx = L + pw + 16, ly = T;
  o += fmt::format("<g class=\"legend\"><rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"220\" height=\"{}\" fill=\"#ffffff\" "
                   "fill-opacity=\"0.85\" stroke=\"#cccccc\"/>\n",
                   lx, ly, closer ? 58 : 40);
  o += fmt::format("<line x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" stroke=\"#1f4e79\" stroke-width=\"2\"/>"
                   "<text x=\"{:.2f}\" y=\"{:.2f}\">mean over replications</text>\n",
                   lx + 8, ly + 13, lx + 32, ly + 13, lx + 38, ly + 17);
  o += fmt::format("<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"24\" height=\"10\" fill=\"#4a7fb5\" fill-opacity=\"0.2\"/>"
                   "<text x=\"{:.2f}\" y=\"{:.2f}\">95% CI (mean +- ci95)</text>\n",
                   lx + 8, ly + 24, lx + 38, ly + 33);
  if (closer)
    o += fmt::format("<line x1=\"{:.2f}\" y1=\"{:.2f}\" x2=\"{:.2f}\" y2=\"{:.2f}\" stroke=\"#b5544a\" "
                     "stroke-dasharray=\"6 4\"/><text x=\"{:.2f}\" y=\"{:.2f}\">ground truth</text>\n",
                     lx + 8, ly + 47, lx + 32, ly + 47, lx + 38, ly + 51);
  o += "</g>\n</svg>\n";
  return o;
}
}  // namespace

std::string History::plot_svg(const std::string& metric, const std::string& model, bool log_scale) const {
  return svg_for(series(metric, model), log_scale);
}

std::string History::plot_html(const std::string& metric, const std::string& model, bool log_scale) const {
  const HistorySeries s = series(metric, model);
  const std::string title = fmt::format("{} of {} over commits", s.metric, s.model);
  std::string o =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + html_escape(title) +
      "</title>\n<style>body{font-family:sans-serif;margin:2em;color:#222}table{border-collapse:collapse}"
      "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}th{background:#f3f3f3}"
      "td.c{font-family:monospace;text-align:left}</style>\n</head>\n<body>\n<h1>" +
      html_escape(title) + "</h1>\n<p>" + html_escape(direction_words(s.direction)) + "; history " +
      html_escape(path_) + "; the band is mean &#177; ci95 over each run's replications.</p>\n" + svg_for(s, log_scale) +
      "<table>\n<tr><th>run</th><th>commit</th><th>added (UTC)</th><th>mean</th><th>ci95</th><th>replications</th></tr>\n";
  for (const auto& p : s.points)
    o += fmt::format("<tr><td>{}</td><td class=\"c\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", p.run,
                     html_escape(p.commit), html_escape(p.added_utc), fmt_num(p.mean), fmt_num(p.ci95), p.values.size());
  o += "</table>\n</body>\n</html>\n";
  return o;
}

std::string history_plot_svg(const std::string& db_path, const std::string& metric, const std::string& model) {
  return History::open(db_path, false).plot_svg(metric, model);
}

}  // namespace unihm
