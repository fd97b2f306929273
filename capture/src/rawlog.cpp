// Demonstrations as MRPT rawlogs (docs/rawlog.md).
#include "dexpbd/capture/rawlog.hpp"

#include <mrpt/core/Clock.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/obs/CObservationComment.h>
#include <mrpt/obs/CObservationRawDAQ.h>
#include <mrpt/obs/CObservationRobotPose.h>
#include <mrpt/obs/CRawlog.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/serialization/CArchive.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "dexpbd/core/error.hpp"

namespace dexpbd::capture {

namespace fs = std::filesystem;
using core::Json;
using mrpt::obs::CObservation;
using mrpt::obs::CObservationComment;
using mrpt::obs::CObservationRawDAQ;
using mrpt::obs::CObservationRobotPose;
using mrpt::obs::CSensoryFrame;

namespace {

using OrderedJson = nlohmann::ordered_json;

constexpr std::size_t kNumJoints = 20;
constexpr const char* kFormatName = "dexpbd.demonstration.rawlog";
constexpr const char* kTimeEpoch = "1970-01-01T00:00:00Z";
constexpr double kTicksPerSecond = 1e7;  // mrpt::Clock counts 100 ns ticks
constexpr double kMaxAbsTime = 1e9;      // [s] keeps t * 1e7 well inside int64
constexpr int kCompressionLevel = 6;
constexpr std::size_t kChunk = std::size_t{1} << 20;

std::string indexed(const std::string& element, std::size_t i) {
  return element + "[" + std::to_string(i) + "]";
}

std::string record_where(const std::string& file, std::size_t record) {
  return file + ": record " + std::to_string(record);
}

// The innermost "Message:" of an MRPT exception (its text nests the exceptions it wrapped and
// adds call stacks), or the first line of any other exception.
std::string short_message(const std::string& text) {
  const std::string key = "Message:";
  const std::size_t at = text.rfind(key);
  std::size_t begin = at == std::string::npos ? 0 : at + key.size();
  while (begin < text.size() && text[begin] == ' ') ++begin;
  const std::size_t end = text.find('\n', begin);
  return text.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

mrpt::Clock::time_point timestamp_of(double t) {
  return mrpt::Clock::fromDouble(0.0) + mrpt::Clock::duration(std::llround(t * kTicksPerSecond));
}

double seconds_of(mrpt::Clock::time_point stamp) {
  return static_cast<double>((stamp - mrpt::Clock::fromDouble(0.0)).count()) / kTicksPerSecond;
}

mrpt::poses::CPose3D to_mrpt(const Eigen::Isometry3d& X) {
  mrpt::math::CMatrixDouble44 H;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) H(r, c) = X.matrix()(r, c);
  }
  return mrpt::poses::CPose3D(H);  // copies the rotation matrix and translation as they are
}

Eigen::Isometry3d from_mrpt(const mrpt::poses::CPose3D& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const mrpt::math::CMatrixDouble33& R = pose.getRotationMatrix();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.matrix()(r, c) = R(r, c);
  }
  X.matrix()(0, 3) = pose.x();
  X.matrix()(1, 3) = pose.y();
  X.matrix()(2, 3) = pose.z();
  return X;
}

std::string class_name(const mrpt::rtti::CObject& object) {
  return object.GetRuntimeClass()->className;
}

// ---------------------------------------------------------------- archives

// An MRPT archive that appends to a byte string.
class StringWriter final : public mrpt::serialization::CArchive {
 public:
  explicit StringWriter(std::string& out) : out_(out) {}
  std::string getArchiveDescription() const override { return "dexpbd rawlog buffer"; }

 protected:
  size_t write(const void* buf, size_t len) override {
    out_.append(static_cast<const char*>(buf), len);
    return len;
  }
  size_t read(void*, size_t) override { throw std::logic_error("StringWriter is write-only"); }

 private:
  std::string& out_;
};

// An MRPT archive over decompressed bytes that never returns fewer bytes than asked for: MRPT
// does not check short reads, so a read past the end throws (and is remembered) instead of
// leaving a value partly filled.
class StrictReader final : public mrpt::serialization::CArchive {
 public:
  explicit StrictReader(const std::string& data) : data_(data) {}
  std::string getArchiveDescription() const override { return "dexpbd rawlog reader"; }
  bool at_end() const { return position_ == data_.size(); }
  bool overran() const { return overran_; }

 protected:
  size_t write(const void*, size_t) override {
    throw std::logic_error("StrictReader is read-only");
  }
  size_t read(void* buf, size_t len) override {
    if (len > data_.size() - position_) {
      overran_ = true;
      throw mrpt::serialization::CExceptionEOF("the data ends inside a record");
    }
    std::memcpy(buf, data_.data() + position_, len);
    position_ += len;
    return len;
  }

 private:
  const std::string& data_;
  std::size_t position_ = 0;
  bool overran_ = false;
};

// All decompressed bytes of a gzip file (a file that is not gzip is read as it is). InputError
// when it cannot be opened or its compressed data is corrupt.
std::string read_gzip(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(path.string(),
                     fs::exists(path, ec) ? "not a regular file" : "cannot open file for reading");
  }
  mrpt::io::CFileGZInputStream in;
  std::string error;
  bool opened = false;
  try {
    opened = in.open(path.string(), error);
  } catch (const std::exception& e) {
    error = short_message(e.what());
  }
  if (!opened) {
    throw InputError(path.string(),
                     "cannot open file for reading" + (error.empty() ? "" : ": " + error));
  }
  std::string data;
  std::string buffer(kChunk, '\0');
  for (;;) {
    const std::size_t got = in.Read(buffer.data(), buffer.size());
    if (got == 0) break;
    if (got > buffer.size()) {  // gzread returned -1
      throw InputError(path.string(), "corrupt gzip data after " + std::to_string(data.size()) +
                                          " decompressed bytes");
    }
    data.append(buffer.data(), got);
  }
  return data;
}

// Writes `bytes` gzip-compressed to a temporary file next to `path`, reads it back, compares,
// then renames it over `path`.
void write_gzip_atomic(const std::string& bytes, const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  if (path.filename().empty()) throw InputError(path.string(), "not a file name");
  const fs::path directory = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const fs::path temporary =
      directory / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                   std::to_string(counter.fetch_add(1)));
  const auto fail = [&](const std::string& what) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw InputError(path.string(), what);
  };
  {
    mrpt::io::CFileGZOutputStream out;
    std::string error;
    bool opened = false;
    try {
      opened = out.open(temporary.string(), kCompressionLevel, error);
    } catch (const std::exception& e) {
      error = short_message(e.what());
    }
    if (!opened) {
      fail("cannot create a file in folder '" + directory.string() +
           "' (does it exist and is it writable?)" + (error.empty() ? "" : ": " + error));
    }
    for (std::size_t offset = 0; offset < bytes.size(); offset += kChunk) {
      const std::size_t n = std::min(kChunk, bytes.size() - offset);
      if (out.Write(bytes.data() + offset, n) != n) {
        out.close();
        fail("write failed (disk full?)");
      }
    }
    out.close();
  }
  // gzclose's result is not reported by MRPT: reading the file back is the check that the last
  // buffer and the gzip trailer reached the disk.
  bool same = false;
  try {
    same = read_gzip(temporary) == bytes;
  } catch (const InputError&) {
    same = false;
  }
  if (!same) fail("write failed: the written file does not read back (disk full?)");
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) fail("cannot replace file: " + ec.message());
}

// ---------------------------------------------------------------- streams and labels

enum class StreamKind { kQ, kForces, kWrist, kMeasuredFrame, kObjectPose, kConfidence };

struct Stream {
  StreamKind kind = StreamKind::kQ;
  std::size_t index = 0;  // hand or object
  std::string frame;      // kMeasuredFrame
};

// The sensor label of every stream that has samples, in the order the sample records hold
// them (contacts, a comment, follow them: MRPT does not store a comment's label). InputError
// naming `where` when two streams would share a label.
std::vector<std::pair<std::string, Stream>> stream_labels(const Demonstration& d,
                                                          const std::string& where) {
  std::vector<std::pair<std::string, Stream>> labels;
  std::map<std::string, std::string> owner;  // label -> element, for the collision message
  const auto add = [&](const std::string& label, Stream stream, const std::string& element) {
    if (const auto it = owner.find(label); it != owner.end()) {
      throw InputError(where + ": " + element,
                       "rawlog observation label '" + label + "' is also the label of " +
                           it->second + " (labels must be unique; rename the hand or object)");
    }
    owner.emplace(label, element);
    labels.emplace_back(label, std::move(stream));
  };
  for (std::size_t i = 0; i < d.hands.size(); ++i) {
    const HandTrack& h = d.hands[i];
    const std::string e = indexed("hands", i);
    if (!h.q_valid.empty()) add(h.name + ".q", {StreamKind::kQ, i, {}}, e + ".q");
    if (!h.forces_valid.empty()) {
      add(h.name + ".forces", {StreamKind::kForces, i, {}}, e + ".forces");
    }
    if (!h.wrist_valid.empty()) {
      add(h.name + ".wrist", {StreamKind::kWrist, i, {}}, e + ".X_WWrist");
      for (const auto& [frame, poses] : h.measured_frames) {
        add(h.name + ".measured." + frame, {StreamKind::kMeasuredFrame, i, frame},
            e + ".measured_frames." + frame);
      }
    }
  }
  for (std::size_t i = 0; i < d.objects.size(); ++i) {
    const std::string e = indexed("objects", i);
    add(d.objects[i].name, {StreamKind::kObjectPose, i, {}}, e + ".X_WO");
    add(d.objects[i].name + ".confidence", {StreamKind::kConfidence, i, {}}, e + ".confidence");
  }
  return labels;
}

// ---------------------------------------------------------------- writing

OrderedJson numbers_json(const double* values, std::size_t n) {
  OrderedJson j = OrderedJson::array();
  for (std::size_t i = 0; i < n; ++i) j.push_back(values[i]);
  return j;
}

OrderedJson exact_pose_json(const Eigen::Isometry3d& X) {
  OrderedJson rotation = OrderedJson::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) rotation.push_back(X.linear()(r, c));
  }
  return OrderedJson{{"translation", numbers_json(X.translation().data(), 3)},
                     {"rotation_row_major", rotation}};
}

std::string metadata_text(const Demonstration& d) {
  OrderedJson j;
  j["format"] = kFormatName;
  j["format_version"] = kRawlogFormatVersion;
  j["schema_version"] = d.schema_version;
  j["name"] = d.name;
  j["task"] = d.task;
  j["rate_hz"] = d.rate_hz;
  j["time_epoch"] = kTimeEpoch;
  j["t"] = d.t;
  j["hands"] = OrderedJson::array();
  for (const HandTrack& h : d.hands) {
    OrderedJson frames = OrderedJson::array();
    for (const auto& [frame, poses] : h.measured_frames) frames.push_back(frame);
    j["hands"].push_back({{"name", h.name},
                          {"hand",
                           {{"side", core::to_string(h.hand.side)},
                            {"hand_length", h.hand.hand_length},
                            {"hand_breadth", h.hand.hand_breadth},
                            {"name_prefix", h.hand.name_prefix}}},
                          {"q", !h.q_valid.empty()},
                          {"wrist", !h.wrist_valid.empty()},
                          {"forces", !h.forces_valid.empty()},
                          {"force_channels", h.force_channels},
                          {"measured_frames", frames}});
  }
  j["objects"] = OrderedJson::array();
  for (const ObjectTrack& o : d.objects) {
    j["objects"].push_back({{"name", o.name}, {"object_id", o.object_id}});
  }
  if (d.table) {
    OrderedJson table = exact_pose_json(d.table->X_WT);
    table["size"] = numbers_json(d.table->size.data(), 3);
    j["table"] = table;
  } else {
    j["table"] = nullptr;
  }
  j["obstacles"] = OrderedJson::array();
  for (const core::SceneObstacle& o : d.obstacles) {
    OrderedJson obstacle = exact_pose_json(o.X_WO);
    obstacle["name"] = o.name;
    if (o.kind == core::SceneObstacle::Kind::kBox) {
      obstacle["box"] = numbers_json(o.size.data(), 3);
    } else {
      obstacle["mesh"] = o.mesh.generic_string();
      obstacle["scale"] = numbers_json(o.mesh_scale.data(), 3);
    }
    j["obstacles"].push_back(obstacle);
  }
  j["num_contacts"] = d.contacts.size();
  j["provenance"] = OrderedJson::array();
  for (const SourceFile& s : d.provenance) {
    j["provenance"].push_back(
        {{"device", s.device}, {"path", s.path}, {"sha256", s.sha256}, {"bytes", s.bytes}});
  }
  j["import_report"] = OrderedJson(d.import_report);
  return j.dump(1);
}

std::string contacts_text(const std::vector<ContactSample>& contacts, std::size_t begin,
                          std::size_t end) {
  OrderedJson j = OrderedJson::array();
  for (std::size_t i = begin; i < end; ++i) {
    const ContactSample& c = contacts[i];
    j.push_back({{"a", c.a},
                 {"b", c.b},
                 {"distance", c.distance},
                 {"p_WA", numbers_json(c.p_WA.data(), 3)},
                 {"p_WB", numbers_json(c.p_WB.data(), 3)},
                 {"nhat_BA_W", numbers_json(c.nhat_BA_W.data(), 3)}});
  }
  return j.dump();
}

template <typename T>
std::shared_ptr<T> stamped(const std::string& label, mrpt::Clock::time_point stamp) {
  auto observation = std::make_shared<T>();
  observation->sensorLabel = label;
  observation->timestamp = stamp;
  return observation;
}

CObservation::Ptr daq(const std::string& label, mrpt::Clock::time_point stamp, double rate_hz,
                      const double* values, std::size_t n) {
  auto o = stamped<CObservationRawDAQ>(label, stamp);
  o->AIN_double.assign(values, values + n);
  o->AIN_channel_count = static_cast<std::uint16_t>(n);
  o->sample_rate = rate_hz;
  return o;
}

CObservation::Ptr robot_pose(const std::string& label, mrpt::Clock::time_point stamp,
                             const Eigen::Isometry3d& X) {
  auto o = stamped<CObservationRobotPose>(label, stamp);
  o->pose.mean = to_mrpt(X);
  return o;
}

// The sensory frame of sample k; `contact` is the index of the first contact at or after k.
CSensoryFrame sample_frame(const Demonstration& d,
                           const std::vector<std::pair<std::string, Stream>>& labels, std::size_t k,
                           std::size_t& contact) {
  CSensoryFrame sf;
  const mrpt::Clock::time_point stamp = timestamp_of(d.t[k]);
  for (const auto& [label, s] : labels) {
    switch (s.kind) {
      case StreamKind::kQ: {
        const HandTrack& h = d.hands[s.index];
        if (h.q_valid[k]) {
          sf.insert(daq(label, stamp, d.rate_hz, h.q[k].data(), kNumJoints));
        }
        break;
      }
      case StreamKind::kForces: {
        const HandTrack& h = d.hands[s.index];
        if (h.forces_valid[k]) {
          sf.insert(daq(label, stamp, d.rate_hz, h.forces[k].data(), h.force_channels.size()));
        }
        break;
      }
      case StreamKind::kWrist: {
        const HandTrack& h = d.hands[s.index];
        if (h.wrist_valid[k]) sf.insert(robot_pose(label, stamp, h.X_WWrist[k]));
        break;
      }
      case StreamKind::kMeasuredFrame: {
        const HandTrack& h = d.hands[s.index];
        if (h.wrist_valid[k]) sf.insert(robot_pose(label, stamp, h.measured_frames.at(s.frame)[k]));
        break;
      }
      case StreamKind::kObjectPose: {
        const ObjectTrack& o = d.objects[s.index];
        if (o.valid[k]) sf.insert(robot_pose(label, stamp, o.X_WO[k]));
        break;
      }
      case StreamKind::kConfidence:
        sf.insert(daq(label, stamp, d.rate_hz, &d.objects[s.index].confidence[k], 1));
        break;
    }
  }
  std::size_t end = contact;
  while (end < d.contacts.size() && static_cast<std::size_t>(d.contacts[end].sample) == k) ++end;
  if (end > contact) {
    auto c = stamped<CObservationComment>("", stamp);
    c->text = contacts_text(d.contacts, contact, end);
    sf.insert(c);
  }
  contact = end;
  return sf;
}

// ---------------------------------------------------------------- reading the metadata

class MetadataReader {
 public:
  explicit MetadataReader(std::string where) : where_(std::move(where)) {}

  [[noreturn]] void fail(const std::string& element, const std::string& what) const {
    throw InputError(element.empty() ? where_ : where_ + ": " + element, what);
  }

  // An object with exactly these keys.
  void object(const Json& j, const std::string& element,
              const std::vector<std::string>& keys) const {
    if (!j.is_object()) fail(element, std::string("expected an object, got ") + j.type_name());
    for (const auto& [key, value] : j.items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        std::string list;
        for (const std::string& k : keys) list += (list.empty() ? "" : ", ") + k;
        fail(element, "unknown key '" + key + "' (expected " + list + ")");
      }
    }
    for (const std::string& key : keys) {
      if (!j.contains(key)) fail(element, "field '" + key + "' missing");
    }
  }

  static std::string member(const std::string& element, const std::string& key) {
    return element.empty() ? key : element + "." + key;
  }

  double number(const Json& j, const std::string& element) const {
    if (!j.is_number()) fail(element, std::string("expected a number, got ") + j.type_name());
    return j.get<double>();
  }
  std::string string(const Json& j, const std::string& element) const {
    if (!j.is_string()) fail(element, std::string("expected a string, got ") + j.type_name());
    return j.get<std::string>();
  }
  bool boolean(const Json& j, const std::string& element) const {
    if (!j.is_boolean()) fail(element, std::string("expected true or false, got ") + j.type_name());
    return j.get<bool>();
  }
  std::uint64_t count(const Json& j, const std::string& element) const {
    if (!j.is_number_unsigned() && !(j.is_number_integer() && j.get<std::int64_t>() >= 0)) {
      fail(element, "expected an integer >= 0, got " + j.dump());
    }
    return j.get<std::uint64_t>();
  }
  const Json& array(const Json& j, const std::string& element) const {
    if (!j.is_array()) fail(element, std::string("expected an array, got ") + j.type_name());
    return j;
  }
  Eigen::VectorXd numbers(const Json& j, std::size_t n, const std::string& element) const {
    array(j, element);
    if (j.size() != n) {
      fail(element, "expected " + std::to_string(n) + " numbers, got " + std::to_string(j.size()));
    }
    Eigen::VectorXd v(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) {
      v(static_cast<Eigen::Index>(i)) = number(j[i], indexed(element, i));
    }
    return v;
  }
  std::vector<std::string> strings(const Json& j, const std::string& element) const {
    std::vector<std::string> out;
    for (std::size_t i = 0; i < array(j, element).size(); ++i) {
      out.push_back(string(j[i], indexed(element, i)));
    }
    return out;
  }
  Eigen::Isometry3d exact_pose(const Json& j, const std::string& element) const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = numbers(j["translation"], 3, member(element, "translation"));
    const Eigen::VectorXd R =
        numbers(j["rotation_row_major"], 9, member(element, "rotation_row_major"));
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) X.matrix()(r, c) = R(3 * r + c);
    }
    return X;
  }

 private:
  std::string where_;
};

// The demonstration as the metadata describes it: streams sized by the number of samples,
// every flag 0 and every value the fill value, to be filled from the sample records.
struct Skeleton {
  Demonstration demo;
  std::size_t num_contacts = 0;
};

Skeleton read_metadata(const std::string& text, const std::string& file) {
  const MetadataReader r(record_where(file, 0) + " (metadata)");
  Json j;
  try {
    j = Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    r.fail("", std::string("not a dexpbd demonstration rawlog: the comment is not JSON (") +
                   e.what() + ")");
  }
  if (!j.is_object() || !j.contains("format") || j["format"] != kFormatName) {
    r.fail("format", std::string("not a dexpbd demonstration rawlog (expected \"format\": \"") +
                         kFormatName + "\")");
  }
  r.object(
      j, "",
      {"format", "format_version", "schema_version", "name", "task", "rate_hz", "time_epoch", "t",
       "hands", "objects", "table", "obstacles", "num_contacts", "provenance", "import_report"});
  if (!j["format_version"].is_number_integer() ||
      j["format_version"].get<std::int64_t>() != kRawlogFormatVersion) {
    r.fail("format_version", "unsupported format_version " + j["format_version"].dump() +
                                 " (this build reads " + std::to_string(kRawlogFormatVersion) +
                                 ")");
  }
  if (j["time_epoch"] != kTimeEpoch) {
    r.fail("time_epoch", std::string("unsupported time epoch (expected \"") + kTimeEpoch + "\")");
  }
  Skeleton s;
  Demonstration& d = s.demo;
  if (!j["schema_version"].is_number_integer() ||
      j["schema_version"].get<std::int64_t>() != kDemonstrationSchemaVersion) {
    r.fail("schema_version", "unsupported schema_version " + j["schema_version"].dump() +
                                 " (this build reads " +
                                 std::to_string(kDemonstrationSchemaVersion) + ")");
  }
  d.schema_version = kDemonstrationSchemaVersion;
  d.name = r.string(j["name"], "name");
  d.task = r.string(j["task"], "task");
  d.rate_hz = r.number(j["rate_hz"], "rate_hz");
  const Json& t = r.array(j["t"], "t");
  for (std::size_t k = 0; k < t.size(); ++k) {
    d.t.push_back(r.number(t[k], indexed("t", k)));
    if (!(std::abs(d.t.back()) <= kMaxAbsTime)) {
      r.fail(indexed("t", k), "outside the range of rawlog timestamps (|t| <= 1e9 s)");
    }
  }
  const std::size_t n = d.t.size();

  const Json& hands = r.array(j["hands"], "hands");
  for (std::size_t i = 0; i < hands.size(); ++i) {
    const std::string e = indexed("hands", i);
    const Json& jh = hands[i];
    r.object(jh, e, {"name", "hand", "q", "wrist", "forces", "force_channels", "measured_frames"});
    HandTrack h;
    h.name = r.string(jh["name"], MetadataReader::member(e, "name"));
    const std::string eh = MetadataReader::member(e, "hand");
    r.object(jh["hand"], eh, {"side", "hand_length", "hand_breadth", "name_prefix"});
    const std::string side = r.string(jh["hand"]["side"], MetadataReader::member(eh, "side"));
    if (side == "left") {
      h.hand.side = core::HandSide::kLeft;
    } else if (side == "right") {
      h.hand.side = core::HandSide::kRight;
    } else {
      r.fail(MetadataReader::member(eh, "side"),
             "expected \"left\" or \"right\", got \"" + side + "\"");
    }
    h.hand.hand_length =
        r.number(jh["hand"]["hand_length"], MetadataReader::member(eh, "hand_length"));
    h.hand.hand_breadth =
        r.number(jh["hand"]["hand_breadth"], MetadataReader::member(eh, "hand_breadth"));
    h.hand.name_prefix =
        r.string(jh["hand"]["name_prefix"], MetadataReader::member(eh, "name_prefix"));
    h.force_channels = r.strings(jh["force_channels"], MetadataReader::member(e, "force_channels"));
    if (r.boolean(jh["q"], MetadataReader::member(e, "q"))) {
      h.q_valid.assign(n, 0);
      h.q.assign(n, Eigen::VectorXd::Zero(kNumJoints));
    }
    if (r.boolean(jh["forces"], MetadataReader::member(e, "forces"))) {
      h.forces_valid.assign(n, 0);
      h.forces.assign(n, Eigen::VectorXd::Zero(static_cast<Eigen::Index>(h.force_channels.size())));
    }
    const bool wrist = r.boolean(jh["wrist"], MetadataReader::member(e, "wrist"));
    if (wrist) {
      h.wrist_valid.assign(n, 0);
      h.X_WWrist.assign(n, Eigen::Isometry3d::Identity());
    }
    const std::string ef = MetadataReader::member(e, "measured_frames");
    for (const std::string& frame : r.strings(jh["measured_frames"], ef)) {
      if (h.measured_frames.contains(frame)) r.fail(ef, "duplicate frame '" + frame + "'");
      h.measured_frames[frame].assign(wrist ? n : 0, Eigen::Isometry3d::Identity());
    }
    d.hands.push_back(std::move(h));
  }

  const Json& objects = r.array(j["objects"], "objects");
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string e = indexed("objects", i);
    r.object(objects[i], e, {"name", "object_id"});
    ObjectTrack o;
    o.name = r.string(objects[i]["name"], MetadataReader::member(e, "name"));
    o.object_id = r.string(objects[i]["object_id"], MetadataReader::member(e, "object_id"));
    o.valid.assign(n, 0);
    o.X_WO.assign(n, Eigen::Isometry3d::Identity());
    o.confidence.assign(n, 0.0);
    d.objects.push_back(std::move(o));
  }

  if (!j["table"].is_null()) {
    r.object(j["table"], "table", {"translation", "rotation_row_major", "size"});
    core::SceneTable table;
    table.X_WT = r.exact_pose(j["table"], "table");
    table.size = r.numbers(j["table"]["size"], 3, "table.size");
    d.table = table;
  }
  const Json& obstacles = r.array(j["obstacles"], "obstacles");
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const std::string e = indexed("obstacles", i);
    const Json& jo = obstacles[i];
    core::SceneObstacle o;
    if (jo.is_object() && jo.contains("box")) {
      r.object(jo, e, {"translation", "rotation_row_major", "name", "box"});
      o.kind = core::SceneObstacle::Kind::kBox;
      o.size = r.numbers(jo["box"], 3, MetadataReader::member(e, "box"));
    } else {
      r.object(jo, e, {"translation", "rotation_row_major", "name", "mesh", "scale"});
      o.kind = core::SceneObstacle::Kind::kMesh;
      o.mesh = r.string(jo["mesh"], MetadataReader::member(e, "mesh"));
      o.mesh_scale = r.numbers(jo["scale"], 3, MetadataReader::member(e, "scale"));
    }
    o.name = r.string(jo["name"], MetadataReader::member(e, "name"));
    o.X_WO = r.exact_pose(jo, e);
    d.obstacles.push_back(std::move(o));
  }
  s.num_contacts = r.count(j["num_contacts"], "num_contacts");

  const Json& provenance = r.array(j["provenance"], "provenance");
  for (std::size_t i = 0; i < provenance.size(); ++i) {
    const std::string e = indexed("provenance", i);
    const Json& jp = provenance[i];
    r.object(jp, e, {"device", "path", "sha256", "bytes"});
    d.provenance.push_back(SourceFile{r.string(jp["device"], MetadataReader::member(e, "device")),
                                      r.string(jp["path"], MetadataReader::member(e, "path")),
                                      r.string(jp["sha256"], MetadataReader::member(e, "sha256")),
                                      r.count(jp["bytes"], MetadataReader::member(e, "bytes"))});
  }
  d.import_report = j["import_report"];
  return s;
}

// ---------------------------------------------------------------- reading the samples

mrpt::serialization::CSerializable::Ptr read_record(StrictReader& in, std::size_t record,
                                                    const std::string& file) {
  mrpt::serialization::CSerializable::Ptr object;
  try {
    object = in.ReadObject();
  } catch (const std::exception& e) {
    if (in.overran()) {
      throw InputError(record_where(file, record),
                       record == 0 ? "truncated or not an MRPT rawlog: the data ends inside the "
                                     "first record"
                                   : "truncated: the file ends inside this record");
    }
    throw InputError(record_where(file, record),
                     "not a readable MRPT serialized object (" + short_message(e.what()) + ")");
  }
  if (!object) throw InputError(record_where(file, record), "an empty (null) object");
  return object;
}

class SampleReader {
 public:
  SampleReader(Skeleton& skeleton, const std::string& file) : d_(skeleton.demo), file_(file) {
    for (auto& [label, stream] : stream_labels(skeleton.demo, file)) {
      streams_.emplace(std::move(label), std::move(stream));
    }
  }

  void read(const CSensoryFrame& sf, std::size_t k) {
    const std::string where = record_where(file_, k + 1);
    const mrpt::Clock::time_point stamp = timestamp_of(d_.t[k]);
    std::set<std::string> seen;
    bool contacts = false;
    for (const CObservation::Ptr& observation : sf) {
      if (!observation) throw InputError(where, "an empty (null) observation");
      check_timestamp(*observation, stamp, k, where);
      if (const auto* comment = dynamic_cast<const CObservationComment*>(observation.get())) {
        if (contacts) throw InputError(where, "two contact comments (expected at most one)");
        contacts = true;
        read_contacts(comment->text, k, where + ": contacts");
        continue;
      }
      const std::string& label = observation->sensorLabel;
      const auto it = streams_.find(label);
      if (it == streams_.end()) {
        throw InputError(where, "unexpected observation '" + label + "' (" +
                                    class_name(*observation) +
                                    "): not a stream of this demonstration");
      }
      if (!seen.insert(label).second) {
        throw InputError(where, "two observations labelled '" + label + "'");
      }
      store(*observation, it->second, k, where + ": observation '" + label + "'");
    }
    for (const HandTrack& h : d_.hands) {
      if (h.wrist_valid.empty()) continue;
      const bool wrist = seen.contains(h.name + ".wrist");
      for (const auto& [frame, poses] : h.measured_frames) {
        const std::string label = h.name + ".measured." + frame;
        if (seen.contains(label) != wrist) {
          throw InputError(where, "observation '" + label + "' " +
                                      (wrist ? "missing" : "without '" + h.name + ".wrist'") +
                                      ": measured frames are present exactly where the wrist is");
        }
      }
    }
    for (std::size_t i = 0; i < d_.objects.size(); ++i) {
      if (!seen.contains(d_.objects[i].name + ".confidence")) {
        throw InputError(where, "no observation '" + d_.objects[i].name +
                                    ".confidence' (every sample holds each object's confidence)");
      }
    }
  }

  std::size_t contacts() const { return d_.contacts.size(); }

 private:
  void check_timestamp(const CObservation& observation, mrpt::Clock::time_point stamp,
                       std::size_t k, const std::string& where) const {
    if (observation.timestamp == stamp) return;
    std::ostringstream s;
    s.precision(17);
    s << "observation '" << observation.sensorLabel << "' (" << class_name(observation)
      << "): timestamp " << seconds_of(observation.timestamp) << " s after " << kTimeEpoch
      << ", expected " << seconds_of(stamp) << " s (t[" << k << "] = " << d_.t[k] << ")";
    throw InputError(where, s.str());
  }

  template <typename T>
  static const T& as(const CObservation& observation, const std::string& e) {
    const T* typed = dynamic_cast<const T*>(&observation);
    if (typed == nullptr) {
      throw InputError(e, "expected " + std::string(T::GetRuntimeClassIdStatic().className) +
                              ", got " + class_name(observation));
    }
    return *typed;
  }

  static Eigen::VectorXd values(const CObservation& observation, std::size_t n,
                                const std::string& e) {
    const std::vector<double>& v = as<CObservationRawDAQ>(observation, e).AIN_double;
    if (v.size() != n) {
      throw InputError(e, "expected " + std::to_string(n) + " values in AIN_double, got " +
                              std::to_string(v.size()));
    }
    Eigen::VectorXd out(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) out(static_cast<Eigen::Index>(i)) = v[i];
    return out;
  }

  static Eigen::Isometry3d pose(const CObservation& observation, const std::string& e) {
    return from_mrpt(as<CObservationRobotPose>(observation, e).pose.mean);
  }

  void store(const CObservation& observation, const Stream& s, std::size_t k,
             const std::string& e) {
    switch (s.kind) {
      case StreamKind::kQ: {
        HandTrack& h = d_.hands[s.index];
        h.q[k] = values(observation, kNumJoints, e);
        h.q_valid[k] = 1;
        break;
      }
      case StreamKind::kForces: {
        HandTrack& h = d_.hands[s.index];
        h.forces[k] = values(observation, h.force_channels.size(), e);
        h.forces_valid[k] = 1;
        break;
      }
      case StreamKind::kWrist: {
        HandTrack& h = d_.hands[s.index];
        h.X_WWrist[k] = pose(observation, e);
        h.wrist_valid[k] = 1;
        break;
      }
      case StreamKind::kMeasuredFrame:
        d_.hands[s.index].measured_frames.at(s.frame)[k] = pose(observation, e);
        break;
      case StreamKind::kObjectPose: {
        ObjectTrack& o = d_.objects[s.index];
        o.X_WO[k] = pose(observation, e);
        o.valid[k] = 1;
        break;
      }
      case StreamKind::kConfidence:
        d_.objects[s.index].confidence[k] = values(observation, 1, e)(0);
        break;
    }
  }

  void read_contacts(const std::string& text, std::size_t k, const std::string& e) {
    Json j;
    try {
      j = Json::parse(text);
    } catch (const nlohmann::json::parse_error& error) {
      throw InputError(e, std::string("invalid JSON: ") + error.what());
    }
    if (!j.is_array() || j.empty()) throw InputError(e, "expected a non-empty JSON array");
    for (std::size_t i = 0; i < j.size(); ++i) {
      const MetadataReader r(indexed(e, i));
      const Json& jc = j[i];
      r.object(jc, "", {"a", "b", "distance", "p_WA", "p_WB", "nhat_BA_W"});
      ContactSample c;
      c.sample = static_cast<int>(k);
      c.a = r.string(jc["a"], "a");
      c.b = r.string(jc["b"], "b");
      c.distance = r.number(jc["distance"], "distance");
      c.p_WA = r.numbers(jc["p_WA"], 3, "p_WA");
      c.p_WB = r.numbers(jc["p_WB"], 3, "p_WB");
      c.nhat_BA_W = r.numbers(jc["nhat_BA_W"], 3, "nhat_BA_W");
      d_.contacts.push_back(c);
    }
  }

  Demonstration& d_;
  std::string file_;
  std::map<std::string, Stream> streams_;
};

}  // namespace

void export_rawlog(const Demonstration& demo, const fs::path& path) {
  const std::string where = path.string();
  validate(demo, where);
  for (std::size_t k = 0; k < demo.t.size(); ++k) {
    if (std::abs(demo.t[k]) > kMaxAbsTime) {
      throw InputError(where + ": " + indexed("t", k),
                       "outside the range of rawlog timestamps (|t| <= 1e9 s)");
    }
  }
  for (std::size_t i = 0; i < demo.hands.size(); ++i) {
    if (demo.hands[i].force_channels.size() > std::numeric_limits<std::uint16_t>::max()) {
      throw InputError(where + ": " + indexed("hands", i) + ".force_channels",
                       "more channels than a CObservationRawDAQ counts (65535)");
    }
  }
  const std::vector<std::pair<std::string, Stream>> labels = stream_labels(demo, where);

  std::string bytes;
  StringWriter archive(bytes);
  try {
    CSensoryFrame header;
    auto comment = stamped<CObservationComment>(
        "", demo.t.empty() ? timestamp_of(0.0) : timestamp_of(demo.t.front()));
    comment->text = metadata_text(demo);
    header.insert(comment);
    archive << header;
    std::size_t contact = 0;
    for (std::size_t k = 0; k < demo.t.size(); ++k) {
      archive << sample_frame(demo, labels, k, contact);
    }
  } catch (const nlohmann::json::type_error& e) {
    throw InputError(where, std::string("cannot encode a string: ") + e.what());
  }
  write_gzip_atomic(bytes, path);
}

Demonstration import_rawlog(const fs::path& path) {
  const std::string file = path.string();
  const std::string data = read_gzip(path);
  StrictReader in(data);
  if (in.at_end()) throw InputError(record_where(file, 0), "missing: the file is empty");

  const auto header = read_record(in, 0, file);
  const auto* frame = dynamic_cast<const CSensoryFrame*>(header.get());
  const CObservationComment* comment =
      frame != nullptr && frame->size() == 1
          ? dynamic_cast<const CObservationComment*>(frame->getObservationByIndex(0).get())
          : nullptr;
  if (comment == nullptr) {
    throw InputError(
        record_where(file, 0),
        "not a dexpbd demonstration rawlog: expected a mrpt::obs::CSensoryFrame "
        "holding one mrpt::obs::CObservationComment (the metadata), got " +
            class_name(*header) +
            (frame != nullptr ? " with " + std::to_string(frame->size()) + " observations"
                              : std::string()));
  }
  Skeleton skeleton = read_metadata(comment->text, file);
  const std::size_t n = skeleton.demo.t.size();
  SampleReader samples(skeleton, file);
  for (std::size_t k = 0; k < n; ++k) {
    if (in.at_end()) {
      throw InputError(record_where(file, k + 1),
                       "missing: the file ends after " + std::to_string(k + 1) +
                           " records, the metadata announces " + std::to_string(n + 1) +
                           " (1 + one per sample); truncated?");
    }
    const auto record = read_record(in, k + 1, file);
    const auto* sf = dynamic_cast<const CSensoryFrame*>(record.get());
    if (sf == nullptr) {
      throw InputError(record_where(file, k + 1),
                       "expected the mrpt::obs::CSensoryFrame of sample " + std::to_string(k) +
                           ", got " + class_name(*record));
    }
    samples.read(*sf, k);
  }
  if (!in.at_end()) {
    throw InputError(record_where(file, n + 1),
                     "unexpected data after the last sample (the metadata announces " +
                         std::to_string(n) + " samples)");
  }
  if (samples.contacts() != skeleton.num_contacts) {
    throw InputError(file, "the sample records hold " + std::to_string(samples.contacts()) +
                               " contacts, the metadata announces " +
                               std::to_string(skeleton.num_contacts));
  }
  validate(skeleton.demo, file);
  return std::move(skeleton.demo);
}

RawlogSummary summarize_rawlog(const fs::path& path) {
  std::error_code ec;
  mrpt::obs::CRawlog rawlog;
  bool loaded = false;
  std::string error;
  try {
    loaded = fs::is_regular_file(path, ec) && rawlog.loadFromRawLogFile(path.string());
  } catch (const std::exception& e) {
    error = " (" + short_message(e.what()) + ")";
  }
  if (!loaded) throw InputError(path.string(), "MRPT cannot open it as a rawlog" + error);
  RawlogSummary summary;
  const auto add = [&summary](RawlogSummary::Record& record, const CObservation& o) {
    record.observations.push_back({class_name(o), o.sensorLabel, seconds_of(o.timestamp)});
    ++summary.observation_counts[class_name(o)];
  };
  for (std::size_t i = 0; i < rawlog.size(); ++i) {
    const mrpt::serialization::CSerializable::Ptr object = rawlog.getAsGeneric(i);
    RawlogSummary::Record record;
    record.class_name = class_name(*object);
    if (const auto* sf = dynamic_cast<const CSensoryFrame*>(object.get())) {
      for (const CObservation::Ptr& o : *sf) add(record, *o);
    } else if (const auto* o = dynamic_cast<const CObservation*>(object.get())) {
      add(record, *o);
    }
    summary.records.push_back(std::move(record));
  }
  return summary;
}

}  // namespace dexpbd::capture
