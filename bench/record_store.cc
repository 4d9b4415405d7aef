#include "bench/record_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <thread>
#include <vector>

#include "bench/run_record.h"
#include "config/json_archive.h"
#include "harness/errors.h"

namespace servobench {
namespace fs = std::filesystem;
namespace {

std::vector<fs::path> FilesIn(const fs::path& folder, const std::string& extension) {
  std::vector<fs::path> paths;
  if (!fs::is_directory(folder)) return paths;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(".tmp-", 0) != 0 && entry.path().extension() == extension) paths.push_back(entry.path());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

// Visits the whole lines of a .jsonl file: a last line without its newline is a write
// that never finished (skipped).
void ForEachLine(const fs::path& path, const std::function<void(const std::string&, int)>& visit_line) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw EnvironmentError("cannot read '" + path.string() + "'");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (in.eof()) break;   // no newline after it: torn
    if (!line.empty()) visit_line(line, number);
  }
}

// The length of path's whole lines: everything up to and including its last newline.
off_t WholeLinesLength(int fd) {
  const off_t size = lseek(fd, 0, SEEK_END);
  if (size <= 0) return 0;
  char c = 0;
  if (pread(fd, &c, 1, size - 1) == 1 && c == '\n') return size;
  std::vector<char> block(4096);
  for (off_t end = size; end > 0;) {
    const off_t start = std::max<off_t>(0, end - static_cast<off_t>(block.size()));
    const ssize_t n = pread(fd, block.data(), end - start, start);
    if (n <= 0) break;
    for (ssize_t i = n - 1; i >= 0; --i) {
      if (block[i] == '\n') return start + i + 1;
    }
    end = start;
  }
  return 0;
}

// The keys a record leads with: what summaries and resumes read, so that they can stop
// parsing a record there (records of older builds, with sorted keys, are parsed whole).
constexpr const char* kLeadingKeys[] = {"schema", "id", "index", "metrics", "metadata"};

// A DOM parser that stops at the first top-level key once it has every kept key: the rest
// of a long record (its configuration, calibrations, timings) is never lexed.
class LeadingKeysParser : public nlohmann::detail::json_sax_dom_parser<nlohmann::json> {
 public:
  using Base = nlohmann::detail::json_sax_dom_parser<nlohmann::json>;
  LeadingKeysParser(nlohmann::json& result, const std::set<std::string>& keep) : Base(result, true), keep_(keep) {}
  bool start_object(std::size_t n) { Deeper(); return Base::start_object(n); }
  bool end_object() { --depth_; return Base::end_object(); }
  bool start_array(std::size_t n) { Deeper(); return Base::start_array(n); }
  bool end_array() { --depth_; return Base::end_array(); }
  bool key(std::string& k) {
    if (depth_ == 1) {
      if (found_ == keep_.size()) return false;   // stop: nothing later is read
      found_ += keep_.count(k);
    }
    return Base::key(k);
  }

 private:
  void Deeper() {
    if (++depth_ > kMaxJsonDepth) throw std::invalid_argument("nested too deep");
  }
  const std::set<std::string>& keep_;
  int depth_ = 0;
  size_t found_ = 0;
};

// A record file as RecordText writes it, indented, ends with its closing brace alone on the
// last line; a file cut short anywhere (a crash of the machine before it was synced) does
// not, since every inner brace is indented.
bool WholeRecordFile(const std::string& text) {
  const size_t n = text.size();
  return n >= 2 && text[n - 1] == '\n' && text[n - 2] == '}' && (n == 2 || text[n - 3] == '\n');
}

nlohmann::json ParseRecord(const std::string& text, const std::set<std::string>* keep) {
  if (!keep) return ParseJsonStrict(text);
  nlohmann::json record;
  LeadingKeysParser parser(record, *keep);
  nlohmann::json::sax_parse(text, &parser);   // false: stopped early; errors throw
  if (!record.is_object()) throw std::invalid_argument("a record is an object");
  for (auto it = record.begin(); it != record.end();) it = keep->count(it.key()) ? std::next(it) : record.erase(it);
  return record;
}

}  // namespace

std::string RecordText(const nlohmann::json& record, int indent) {
  nlohmann::ordered_json ordered;
  for (const char* k : kLeadingKeys) {
    if (record.contains(k)) ordered[k] = record[k];
  }
  for (auto it = record.begin(); it != record.end(); ++it) {
    if (!ordered.contains(it.key())) ordered[it.key()] = it.value();
  }
  return ordered.dump(indent);
}

RecordLayout ParseRecordLayout(const std::string& name) {
  if (name == "files") return RecordLayout::kFiles;
  if (name == "jsonl") return RecordLayout::kJsonLines;
  throw UsageError("--layout '" + name + "': expected files or jsonl");
}

std::string ShardTaskName(int shard_index, int shard_count) {
  return "shard-" + std::to_string(shard_index) + "-of-" + std::to_string(shard_count);
}

void ForEachRecord(const fs::path& dir,
                   const std::function<void(nlohmann::json&&, const std::string&)>& visit,
                   const std::set<std::string>* keep) {
  // records are parsed in batches on every core, then visited in order: parsing is most
  // of what reading 10^5 records costs
  struct Item {
    std::string text, where;   // a file's record is read by the parsing thread (text empty)
    bool from_file = false;
    nlohmann::json record;
    bool ok = true;
  };
  std::vector<Item> batch;
  auto flush = [&] {
    const size_t threads = std::max(1u, std::min(4u, std::thread::hardware_concurrency()));
    auto parse = [&](size_t first) {
      for (size_t i = first; i < batch.size(); i += threads) {
        try {
          if (batch[i].from_file) {
            std::ifstream in(batch[i].where, std::ios::binary);
            batch[i].text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
          }
          // parsing stops after the leading keys, which a torn file may still hold: a file
          // that does not end as RecordText ends one is parsed whole (and fails if torn)
          const bool whole = !batch[i].from_file || WholeRecordFile(batch[i].text);
          batch[i].record = ParseRecord(batch[i].text, whole ? keep : nullptr);
          if (!whole && keep) {
            nlohmann::json& r = batch[i].record;
            if (!r.is_object()) throw std::invalid_argument("a record is an object");
            for (auto it = r.begin(); it != r.end();) it = keep->count(it.key()) ? std::next(it) : r.erase(it);
          }
        } catch (const std::exception&) {
          batch[i].ok = false;
        }
        batch[i].text = std::string();
      }
    };
    std::vector<std::thread> pool;
    for (size_t t = 1; t < threads && batch.size() > 1; ++t) pool.emplace_back(parse, t);
    parse(0);
    for (std::thread& t : pool) t.join();
    for (Item& item : batch) {
      if (!item.ok && item.from_file) {
        // a file that is no whole record (written as zero bytes or torn by a crash of the
        // machine before files were synced): its episode has no record, and runs again
        std::error_code ec;
        const auto bytes = fs::file_size(item.where, ec);
        std::fprintf(stderr, "servobench: warning: '%s' is not a whole record (%s bytes); its episode counts as "
                     "missing (a resumed sweep runs it again)\n", PrintableText(item.where).c_str(),
                     ec ? "?" : std::to_string(bytes).c_str());
        continue;
      }
      if (!item.ok) throw EnvironmentError("corrupt episode record at '" + item.where + "'");
      visit(std::move(item.record), item.where);
    }
    batch.clear();
  };
  auto add = [&](std::string text, std::string where, bool from_file) {
    batch.push_back({std::move(text), std::move(where), from_file, {}, true});
    if (batch.size() >= 1024) flush();
  };
  for (const fs::path& p : FilesIn(dir / "episodes", ".json")) add("", p.string(), true);
  for (const fs::path& p : FilesIn(dir / "records", ".jsonl")) {
    ForEachLine(p, [&](const std::string& line, int number) { add(line, p.string() + ":" + std::to_string(number), false); });
  }
  flush();
}

nlohmann::json RecordOutcome(const nlohmann::json& record) {
  nlohmann::json outcome = record;
  outcome.erase("timings");
  outcome.erase("metadata");
  return outcome;
}

RecordWriter::RecordWriter(const fs::path& dir, RecordLayout layout, const std::string& task, bool durable)
    : dir_(dir), layout_(layout), durable_(durable) {
  const fs::path folder = dir / (layout == RecordLayout::kFiles ? "episodes" : "records");
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw EnvironmentError("cannot create '" + folder.string() + "': " + ec.message());
  if (layout == RecordLayout::kFiles) return;
  path_ = folder / (task + ".jsonl");
}

void RecordWriter::Open() {
  fd_ = open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw EnvironmentError("cannot open '" + path_.string() + "': " + std::strerror(errno));
  // a torn last line (this task was killed mid-write) goes: its episode runs again
  if (ftruncate(fd_, WholeLinesLength(fd_)) != 0) {
    throw EnvironmentError("cannot truncate '" + path_.string() + "': " + std::strerror(errno));
  }
  close(fd_);
  fd_ = open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw EnvironmentError("cannot open '" + path_.string() + "': " + std::strerror(errno));
}

RecordWriter::~RecordWriter() {
  if (fd_ >= 0) close(fd_);
}

void RecordWriter::Write(const std::string& id, const nlohmann::json& record) {
  if (layout_ == RecordLayout::kFiles) {
    WriteFileAtomically((dir_ / "episodes" / (id + ".json")).string(), RecordText(record, 1) + "\n", durable_);
    return;
  }
  if (fd_ < 0) Open();
  const std::string line = RecordText(record, -1) + "\n";   // compact JSON escapes newlines: one line
  size_t written = 0;
  while (written < line.size()) {
    const ssize_t n = write(fd_, line.data() + written, line.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw EnvironmentError("cannot append to '" + path_.string() + "': " + std::strerror(errno));
    written += static_cast<size_t>(n);
  }
  // flushed per episode: on a shared file system the next task or a resume sees it
  if (durable_) fdatasync(fd_);
}

void RemoveRecords(const fs::path& dir, const std::set<std::string>& ids) {
  std::error_code ec;
  for (const std::string& id : ids) fs::remove(dir / "episodes" / (id + ".json"), ec);
  for (const fs::path& p : FilesIn(dir / "records", ".jsonl")) {
    std::string kept;
    bool changed = false;
    ForEachLine(p, [&](const std::string& line, int) {
      static const std::set<std::string> kId = {"id"};
      nlohmann::json record;
      try {
        record = ParseRecord(line, &kId);
      } catch (const std::exception&) {   // not a record: kept as it is
      }
      if (record.is_object() && record.contains("id") && record["id"].is_string() &&
          ids.count(record["id"].get<std::string>())) {
        changed = true;
        return;
      }
      kept += line + "\n";
    });
    if (changed) WriteFileAtomically(p.string(), kept);
  }
}

}  // namespace servobench
