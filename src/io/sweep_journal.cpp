#include "rotorsens/io/sweep_journal.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fcntl.h>
#include <unistd.h>

#include "rotorsens/io/atomic_file.hpp"
#include "rotorsens/io/sweep_json.hpp"

namespace rotorsens::io {
namespace {

namespace fs = std::filesystem;

void writeAll(int fd, const std::string& text, const std::string& path) {
  const off_t start = ::lseek(fd, 0, SEEK_END);
  size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0) {
      // Disk full or the like: cut the partial record off, so the journal stays whole lines.
      if (start >= 0 && ::ftruncate(fd, start) != 0) {}
      throw std::runtime_error("cannot append to '" + path + "'");
    }
    written += static_cast<size_t>(n);
  }
}

}  // namespace

SweepJournal::SweepJournal(std::string directory, const Json& spec, const study::SweepRequest& request, bool resume)
    : directory_(std::move(directory)), request_(request) {
  points_.resize(request.plan.points.size());
  for (auto& p : points_) p.index = -1;
  const bool exists = fs::exists(path("points.jsonl"));
  if (!resume) {
    if (exists)
      throw SpecError({{"-o " + directory_, "a directory that already holds a study (points.jsonl)",
                        "--resume to finish that study, or another output directory"}});
    // Another run's directory (an optimization's spec.json and history.jsonl): its spec.json was
    // replaced by the study's, exit 0, and `optimize --resume` could no longer continue it.
    if (fs::exists(path("spec.json")))
      throw SpecError({{"-o " + directory_,
                        fs::exists(path("history.jsonl")) ? "a directory that holds an optimization (spec.json, history.jsonl)"
                                                          : "a directory that holds a spec.json, which the study would replace",
                        "another output directory (or --resume, to finish the study that spec.json started)"}});
    fs::create_directories(directory_);
    writeFileAtomically(path("spec.json"), spec.dump(2) + "\n");
    writeFileAtomically(path("points.jsonl"), "");
    writeFileAtomically(path("points.csv"), sweepCsvHeader(request_));
    openForAppend();
    return;
  }
  if (!fs::exists(path("spec.json")))
    throw SpecError({{"-o " + directory_, "no spec.json there", "the directory of a study started by rotorsens sweep"}});
  const Json saved = readJsonFile(path("spec.json"));
  const std::string difference = firstDifference(saved, spec);
  if (!difference.empty())
    throw SpecError({{difference, "a spec that differs from " + path("spec.json") + " at this path",
                      "the spec the study was started with (or no spec: --resume alone reads it)"}});
  std::ifstream in(path("points.jsonl"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      study::SweepPointResult point = sweepPointFromJson(Json::parse(line), request_);
      if (points_[point.index].index < 0) points_[point.index] = std::move(point);
    } catch (const Json::exception&) {
      ++dropped_;  // a torn line (the study was killed while writing it): that point is recomputed
    } catch (const std::runtime_error& mismatch) {
      throw SpecError({{path("points.jsonl"), mismatch.what(), "points of the study described by spec.json"}});
    }
  }
  rewriteSorted();  // drops a torn tail before anything is appended after it
}

SweepJournal::~SweepJournal() {
  if (json_fd_ >= 0) ::close(json_fd_);
  if (csv_fd_ >= 0) ::close(csv_fd_);
}

std::string SweepJournal::path(const std::string& file) const { return (fs::path(directory_) / file).string(); }

void SweepJournal::openForAppend() {
  if (json_fd_ >= 0) ::close(json_fd_);
  if (csv_fd_ >= 0) ::close(csv_fd_);
  json_fd_ = ::open(path("points.jsonl").c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  csv_fd_ = ::open(path("points.csv").c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (json_fd_ < 0 || csv_fd_ < 0) throw std::runtime_error("cannot open the journal in '" + directory_ + "'");
}

std::vector<bool> SweepJournal::finished() const {
  std::vector<bool> out(points_.size());
  for (size_t i = 0; i < points_.size(); ++i) out[i] = points_[i].index >= 0;
  return out;
}

int SweepJournal::finishedCount() const {
  int n = 0;
  for (const auto& p : points_) n += p.index >= 0;
  return n;
}

void SweepJournal::append(const study::SweepPointResult& point) {
  writeAll(json_fd_, sweepPointJson(point, request_).dump() + "\n", path("points.jsonl"));
  writeAll(csv_fd_, sweepPointCsv(point, request_), path("points.csv"));
  points_[point.index] = point;
}

void SweepJournal::rewriteSorted() {
  std::string json, csv = sweepCsvHeader(request_);
  for (const auto& p : points_) {
    if (p.index < 0) continue;
    json += sweepPointJson(p, request_).dump() + "\n";
    csv += sweepPointCsv(p, request_);
  }
  writeFileAtomically(path("points.jsonl"), json);
  writeFileAtomically(path("points.csv"), csv);
  openForAppend();
}

}  // namespace rotorsens::io
