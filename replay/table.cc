#include "replay/table.h"

#include <fcntl.h>
#include <google/protobuf/io/zero_copy_stream_impl.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <tuple>
#include <unordered_set>

#include "common/atomic_file.h"
#include "common/least_recent.h"
#include "common/seed.h"
#include "transport/config_loader.h"
#include "transport/frame_codec.h"

namespace xgdrl::replay {
namespace {

constexpr char kCheckpointMagic[8] = {'X', 'G', 'R', 'P', 'C', 'K', 'P', '1'};
// Format 2 ends with a trailer: "XGRPEND1" and the CRC-32 (little-endian)
// of every byte before the trailer.
constexpr uint32_t kCheckpointFormat = 2;
constexpr char kTrailerMagic[8] = {'X', 'G', 'R', 'P', 'E', 'N', 'D', '1'};
constexpr size_t kTrailerBytes = sizeof(kTrailerMagic) + 4;

// Protobuf output into an AtomicFile (which keeps the running CRC); the
// first error is kept in *error.
class AppendStream : public google::protobuf::io::CopyingOutputStream {
 public:
  AppendStream(AtomicFile* file, Status* error) : file_(file), error_(error) {}
  bool Write(const void* buffer, int size) override {
    if (!error_->ok()) return false;
    *error_ = file_->Append(buffer, static_cast<size_t>(size));
    return error_->ok();
  }

 private:
  AtomicFile* file_;
  Status* error_;
};

void PutU32LE(uint32_t v, char* out) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}
uint32_t GetU32LE(const char* in) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= uint32_t{static_cast<uint8_t>(in[i])} << (8 * i);
  return v;
}

// What a scan of a checkpoint file found: the bytes the records may use
// (after the magic, before any trailer) and whether a trailer sealed them.
struct CheckpointExtent {
  uint64_t record_bytes = 0;
  bool sealed = false;
};

// Reads the whole file from `fd` (left at offset 0). A file that ends with
// the trailer must match its CRC (DataLoss "checksum mismatch" otherwise,
// before anything is restored); a file without one is reported unsealed,
// which only format 1 may be.
StatusOr<CheckpointExtent> ScanCheckpoint(int fd, const std::string& path) {
  struct stat st;
  if (::fstat(fd, &st) != 0 ||
      st.st_size < static_cast<off_t>(sizeof(kCheckpointMagic))) {
    return DataLossError(path + ": too short for a replay checkpoint");
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  const uint64_t body = size >= kTrailerBytes ? size - kTrailerBytes : 0;
  // The CRC of everything before the last kTrailerBytes, then those bytes.
  std::vector<char> buffer(1 << 20);
  uint32_t crc = 0;
  char tail[kTrailerBytes] = {};
  for (uint64_t done = 0; done < size;) {
    const bool in_body = done < body;
    char* into = in_body ? buffer.data() : tail + (done - body);
    const uint64_t left = in_body ? body - done : size - done;
    const ssize_t n = ::read(
        fd, into, static_cast<size_t>(std::min<uint64_t>(buffer.size(), left)));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      return DataLossError(path + ": read error at byte " +
                           std::to_string(done));
    }
    if (in_body) crc = Crc32(buffer.data(), static_cast<size_t>(n), crc);
    done += static_cast<uint64_t>(n);
  }
  if (::lseek(fd, 0, SEEK_SET) != 0) {
    return DataLossError(path + ": cannot seek back");
  }
  CheckpointExtent extent;
  extent.sealed = size >= sizeof(kCheckpointMagic) + kTrailerBytes &&
                  std::memcmp(tail, kTrailerMagic, sizeof(kTrailerMagic)) == 0;
  if (extent.sealed && GetU32LE(tail + sizeof(kTrailerMagic)) != crc) {
    return DataLossError(path + ": checksum mismatch (corrupt checkpoint)");
  }
  extent.record_bytes =
      (extent.sealed ? body : size) - sizeof(kCheckpointMagic);
  return extent;
}

// Transition.lap_left's range (NaN fails it).
bool IsLapFraction(float v) { return v >= 0.0f && v <= 1.0f; }

std::string Describe(const proto::TransitionChunk& c) {
  return "chunk actor " + std::to_string(c.actor_id()) + "/" +
         std::to_string(c.incarnation()) + " seq " +
         std::to_string(c.sequence());
}

}  // namespace

TableOptions TableOptions::FromConfig(const proto::RunConfig& config) {
  const proto::ReplayConfig& r = config.replay();
  TableOptions o;
  o.capacity = r.capacity();
  o.prioritized = r.sampler() == proto::ReplayConfig::PRIORITIZED;
  o.priority_exponent = r.priority_exponent();
  o.importance_exponent = r.importance_exponent();
  o.importance_anneal_samples = r.importance_anneal_samples();
  o.importance_exponent_final = o.importance_anneal_samples > 0
                                    ? r.importance_exponent_final()
                                    : r.importance_exponent();
  o.min_size_to_sample = r.min_size_to_sample();
  o.samples_per_insert = r.samples_per_insert();
  o.samples_per_insert_tolerance = r.samples_per_insert_tolerance();
  o.state = transport::StateSpecOf(config);
  o.compress_frames = r.compress_frames();
  o.png_level = static_cast<int>(config.actor().png_compression());
  o.max_chunk_transitions = r.max_chunk_transitions();
  o.max_batch_size = r.max_batch_size();
  o.seed = DeriveSeed(config.seed(), {0x5245504cu /* "REPL" */});
  return o;
}

Table::Table(const TableOptions& options)
    : options_(options),
      frame_stack_(static_cast<uint32_t>(options.state.frame_stack)),
      frame_size_(static_cast<uint32_t>(options.state.frame_size)),
      num_actions_(static_cast<uint32_t>(options.state.num_actions)),
      sampler_(options.prioritized
                   ? MakePrioritizedSampler(options.capacity,
                                            options.priority_exponent)
                   : MakeUniformSampler(options.capacity)),
      rate_limiter_(options.samples_per_insert, options.min_size_to_sample,
                    options.samples_per_insert_tolerance),
      items_(options.capacity),
      rng_(options.seed) {
  XG_CHECK(options.capacity >= 1 && ValidateStateSpec(options.state).ok())
      << "bad table options";
}

Status Table::ValidateChunk(const proto::TransitionChunk& chunk) const {
  // The largest sequence would wrap the stream's next sequence to 0 and
  // make every earlier chunk look new again.
  if (chunk.sequence() == std::numeric_limits<uint64_t>::max()) {
    return InvalidArgumentError(Describe(chunk) +
                                ": sequence would wrap around");
  }
  if (chunk.has_first_unacked_sequence() &&
      chunk.first_unacked_sequence() > chunk.sequence()) {
    return InvalidArgumentError(Describe(chunk) + ": first_unacked_sequence " +
                                std::to_string(chunk.first_unacked_sequence()) +
                                " is after it");
  }
  const int n = chunk.transitions_size();
  if (n < 1 || static_cast<uint32_t>(n) > options_.max_chunk_transitions) {
    return InvalidArgumentError(Describe(chunk) + ": " + std::to_string(n) +
                                " transitions, allowed 1.." +
                                std::to_string(options_.max_chunk_transitions));
  }
  if (static_cast<uint64_t>(n) > rate_limiter_.MaxInsertBatch()) {
    return InvalidArgumentError(
        Describe(chunk) + ": " + std::to_string(n) +
        " transitions can never pass the rate limiter (max " +
        std::to_string(rate_limiter_.MaxInsertBatch()) + ")");
  }
  const size_t max_frames = size_t{2} * frame_stack_ * n;
  if (static_cast<size_t>(chunk.frames_size()) > max_frames) {
    return InvalidArgumentError(
        Describe(chunk) + ": " + std::to_string(chunk.frames_size()) +
        " frames for " + std::to_string(n) + " transitions");
  }
  std::unordered_set<uint64_t> ids;
  for (const proto::Frame& f : chunk.frames()) {
    if (!ids.insert(f.frame_id()).second) {
      return InvalidArgumentError(Describe(chunk) + ": frame id " +
                                  std::to_string(f.frame_id()) + " repeated");
    }
    // An incompressible frame is at most the raw bytes plus PNG overhead;
    // more is hostile (a 64 MB frame was stored once).
    const size_t max_bytes = 2 * size_t{frame_size_} * frame_size_ + 1024;
    if (f.data().size() > max_bytes) {
      return InvalidArgumentError(Describe(chunk) + ": frame " +
                                  std::to_string(f.frame_id()) + " has " +
                                  std::to_string(f.data().size()) + " bytes");
    }
    // The header here; the whole PNG only once the chunk is to be stored
    // (DecodeChunkFrames): a chunk refused RETRY_LATER comes back, often
    // many times, and decoding its frames each time cost the replay more
    // than serving the samples.
    XG_RETURN_IF_ERROR(
        transport::ValidateFrameHeader(f, frame_size_, frame_size_)
            .WithContext(Describe(chunk)));
  }
  for (int i = 0; i < n; ++i) {
    const proto::Transition& t = chunk.transitions(i);
    const std::string where =
        Describe(chunk) + " transition " + std::to_string(i);
    if (static_cast<uint32_t>(t.obs_frame_ids_size()) != frame_stack_ ||
        static_cast<uint32_t>(t.next_obs_frame_ids_size()) != frame_stack_) {
      return InvalidArgumentError(
          where + ": stacks of " + std::to_string(t.obs_frame_ids_size()) +
          " and " + std::to_string(t.next_obs_frame_ids_size()) +
          " frames, expected " + std::to_string(frame_stack_));
    }
    for (uint64_t id : t.obs_frame_ids()) {
      if (!ids.count(id)) {
        return InvalidArgumentError(where + ": frame " + std::to_string(id) +
                                    " not in the chunk");
      }
    }
    for (uint64_t id : t.next_obs_frame_ids()) {
      if (!ids.count(id)) {
        return InvalidArgumentError(where + ": frame " + std::to_string(id) +
                                    " not in the chunk");
      }
    }
    if (t.action() >= num_actions_) {
      return InvalidArgumentError(where + ": action " +
                                  std::to_string(t.action()) +
                                  " >= " + std::to_string(num_actions_));
    }
    if (!std::isfinite(t.reward()) || !std::isfinite(t.priority()) ||
        t.priority() < 0) {
      return InvalidArgumentError(where + ": non-finite reward or priority");
    }
    if (std::fabs(t.reward()) > kMaxAbsReward) {
      return InvalidArgumentError(where + ": reward " +
                                  std::to_string(t.reward()) +
                                  " outside the plausible range");
    }
    if (t.bootstrap_steps() > kMaxBootstrapSteps) {
      return InvalidArgumentError(where + ": bootstrap_steps " +
                                  std::to_string(t.bootstrap_steps()) + " > " +
                                  std::to_string(kMaxBootstrapSteps));
    }
    if ((t.has_lap_left() && !IsLapFraction(t.lap_left())) ||
        (t.has_next_lap_left() && !IsLapFraction(t.next_lap_left()))) {
      return InvalidArgumentError(where + ": lap_left outside [0, 1]");
    }
  }
  return Status::Ok();
}

template <typename Message>
void Table::ReadItemFields(const Message& m, Item* item) {
  item->action = m.action();
  item->reward = m.reward();
  item->terminal = m.terminal();
  item->truncated = m.truncated();
  item->lap_finished = m.lap_finished();
  item->episode = m.episode();
  item->step = m.step();
  item->bootstrap_steps = std::max<uint32_t>(1, m.bootstrap_steps());
  if (m.has_lap_left()) item->lap_left = m.lap_left();
  if (m.has_next_lap_left()) item->next_lap_left = m.next_lap_left();
}

template <typename Message>
void Table::WriteItemFields(const Item& item, Message* m) {
  m->set_action(item.action);
  m->set_reward(item.reward);
  m->set_terminal(item.terminal);
  m->set_truncated(item.truncated);
  m->set_lap_finished(item.lap_finished);
  m->set_actor_id(item.actor_id);
  m->set_episode(item.episode);
  m->set_step(item.step);
  m->set_bootstrap_steps(item.bootstrap_steps);
  if (item.lap_left >= 0) m->set_lap_left(item.lap_left);
  if (item.next_lap_left >= 0) m->set_next_lap_left(item.next_lap_left);
}

Status Table::DecodeChunkFrames(const proto::TransitionChunk& chunk) const {
  // Decoded whole, not only its header: a PNG whose data is garbage would
  // otherwise be stored and fail every batch that samples it.
  std::vector<uint8_t> decoded;
  for (const proto::Frame& f : chunk.frames()) {
    if (f.encoding() != proto::FRAME_PNG_GRAY8) continue;
    XG_RETURN_IF_ERROR(
        transport::DecodeGrayFrame(f, frame_size_, frame_size_, &decoded)
            .WithContext(Describe(chunk)));
  }
  return Status::Ok();
}

StatusOr<proto::ChunkAck> Table::InsertChunk(
    const proto::TransitionChunk& chunk) {
  return Insert(chunk, /*from_log=*/false);
}

StatusOr<proto::ChunkAck> Table::ReinsertLoggedChunk(
    const proto::TransitionChunk& chunk) {
  return Insert(chunk, /*from_log=*/true);
}

StatusOr<proto::ChunkAck> Table::Insert(const proto::TransitionChunk& chunk,
                                        bool from_log) {
  XG_RETURN_IF_ERROR(ValidateChunk(chunk));
  const StreamKey stream{chunk.actor_id(), chunk.incarnation()};
  if (streams_.size() >= kMaxStreams && streams_.count(stream) == 0) {
    ForgetOldestStream();
  }
  auto [it, is_new] = streams_.try_emplace(stream);
  StreamState& state = it->second;
  state.last_seen = ++stream_clock_;
  // A stream we have never seen (fresh actor, or a replay restarted without
  // restore) starts at the oldest chunk the actor still holds.
  if (is_new) {
    state.next_sequence = chunk.has_first_unacked_sequence() && !from_log
                              ? chunk.first_unacked_sequence()
                              : chunk.sequence();
  }

  proto::ChunkAck ack;
  ack.set_actor_id(chunk.actor_id());
  ack.set_incarnation(chunk.incarnation());
  ack.set_sequence(chunk.sequence());
  const uint64_t n = chunk.transitions_size();
  if (chunk.sequence() < state.next_sequence) {
    ++state.duplicates;
    ack.set_result(proto::ChunkAck::DUPLICATE);
  } else if (chunk.sequence() > state.next_sequence) {
    ack.set_result(proto::ChunkAck::OUT_OF_ORDER);
  } else if (!from_log && !chunk.draining() &&
             !rate_limiter_.CanInsert(size(), n)) {
    ack.set_result(proto::ChunkAck::RETRY_LATER);
  } else {
    const Status frames = DecodeChunkFrames(chunk);
    if (!frames.ok()) {
      if (is_new) streams_.erase(it);  // as if it never came
      return frames;
    }
    // Compress before touching the table so that a chunk is stored whole or
    // not at all.
    std::unordered_map<uint64_t, proto::Frame> prepared;
    for (const proto::Frame& f : chunk.frames()) {
      proto::Frame copy = f;
      if (options_.compress_frames) {
        XG_RETURN_IF_ERROR(
            transport::CompressFrameToPng(options_.png_level, &copy));
      }
      prepared.emplace(f.frame_id(), std::move(copy));
    }
    // Handles are looked up per transition, after its eviction, so a frame
    // freed by that eviction is stored again from this chunk's copy.
    auto handle_for = [&](uint64_t id) {
      const uint64_t h = frames_.Find(stream, id);
      return h != 0 ? h : frames_.Intern(stream, prepared.at(id));
    };
    for (const proto::Transition& t : chunk.transitions()) {
      if (size() == options_.capacity) EvictOldest();
      Item item;
      item.frames.reserve(2 * frame_stack_);
      for (uint64_t id : t.obs_frame_ids()) {
        const uint64_t h = handle_for(id);
        frames_.Ref(h);
        item.frames.push_back(h);
      }
      for (uint64_t id : t.next_obs_frame_ids()) {
        const uint64_t h = handle_for(id);
        frames_.Ref(h);
        item.frames.push_back(h);
      }
      ReadItemFields(t, &item);
      item.actor_id = chunk.actor_id();
      item.priority = t.priority() > 0 ? t.priority() : max_priority_;
      max_priority_ = std::max(max_priority_, item.priority);
      Append(std::move(item));
    }
    rate_limiter_.RecordInsert(n);
    ++state.next_sequence;
    ++state.chunks;
    state.transitions += n;
    ack.set_result(proto::ChunkAck::STORED);
  }
  ack.set_expected_sequence(state.next_sequence);
  ack.set_table_size(size());
  return ack;
}

void Table::ForgetOldestStream() {
  if (streams_.empty()) return;
  EraseLeastRecent(&streams_, [](const StreamState& s) { return s.last_seen; });
  ++forgotten_streams_;
}

void Table::EvictOldest() {
  XG_CHECK(size() > 0) << "evicting from an empty table";
  const size_t slot = oldest_key_ % options_.capacity;
  Item& item = items_[slot];
  for (uint64_t h : item.frames) frames_.Unref(h);
  item.frames.clear();
  item.frames.shrink_to_fit();
  sampler_->Remove(slot);
  ++oldest_key_;
  ++evictions_;
}

void Table::Append(Item item) {
  XG_CHECK(size() < options_.capacity) << "append to a full table";
  item.key = next_key_++;
  const size_t slot = item.key % options_.capacity;
  sampler_->Set(slot, item.priority);
  items_[slot] = std::move(item);
}

double Table::importance_exponent() const {
  const uint64_t horizon = options_.importance_anneal_samples;
  if (horizon == 0) return options_.importance_exponent;
  const double f =
      std::min(1.0, static_cast<double>(rate_limiter_.samples()) / horizon);
  return options_.importance_exponent +
         f * (options_.importance_exponent_final -
              options_.importance_exponent);
}

bool Table::CanSample(uint32_t n) const {
  return size() > 0 && rate_limiter_.CanSample(size(), n);
}

StatusOr<proto::SampleBatch> Table::Sample(uint32_t n) {
  if (n == 0 || n > options_.max_batch_size) {
    return InvalidArgumentError("batch size " + std::to_string(n) +
                                " outside 1.." +
                                std::to_string(options_.max_batch_size));
  }
  if (!CanSample(n)) {
    return FailedPreconditionError(
        "rate limiter holds sampling (size " + std::to_string(size()) +
        ", min " + std::to_string(options_.min_size_to_sample) + ")");
  }
  proto::SampleBatch batch;
  const double min_probability = sampler_->MinProbability();
  const double beta = importance_exponent();
  std::unordered_map<uint64_t, uint32_t> frame_index;
  auto index_of = [&](uint64_t handle) {
    auto [it, inserted] = frame_index.try_emplace(
        handle, static_cast<uint32_t>(batch.frames_size()));
    if (inserted) {
      proto::Frame* f = batch.add_frames();
      *f = frames_.Get(handle).frame;
      f->set_frame_id(handle);
    }
    return it->second;
  };
  for (uint32_t i = 0; i < n; ++i) {
    const Sampler::Pick pick = sampler_->Sample(&rng_);
    Item& item = items_[pick.slot];
    ++item.times_sampled;
    proto::SampledItem* out = batch.add_items();
    out->set_key(item.key);
    const uint32_t stack = frame_stack_;
    for (uint32_t j = 0; j < stack; ++j) {
      out->add_obs_frame_indices(index_of(item.frames[j]));
    }
    for (uint32_t j = 0; j < stack; ++j) {
      out->add_next_obs_frame_indices(index_of(item.frames[stack + j]));
    }
    WriteItemFields(item, out);
    out->set_probability(pick.probability);
    // (N P)^-beta / max_j (N P_j)^-beta = (P / P_min)^-beta.
    out->set_importance_weight(static_cast<float>(
        std::pow(pick.probability / min_probability, -beta)));
    out->set_times_sampled(item.times_sampled);
  }
  rate_limiter_.RecordSample(n);
  batch.set_table_size(size());
  return batch;
}

StatusOr<proto::PriorityUpdateAck> Table::UpdatePriorities(
    const proto::PriorityUpdate& update) {
  if (update.keys_size() != update.priorities_size()) {
    return InvalidArgumentError(
        "priority update with " + std::to_string(update.keys_size()) +
        " keys and " + std::to_string(update.priorities_size()) +
        " priorities");
  }
  for (float p : update.priorities()) {
    if (!std::isfinite(p) || p < 0) {
      return InvalidArgumentError("priority " + std::to_string(p) +
                                  " is not finite and >= 0");
    }
  }
  proto::PriorityUpdateAck ack;
  for (int i = 0; i < update.keys_size(); ++i) {
    const uint64_t key = update.keys(i);
    if (key < oldest_key_ || key >= next_key_) {
      ack.set_ignored_keys(ack.ignored_keys() + 1);
      continue;
    }
    const size_t slot = key % options_.capacity;
    items_[slot].priority = update.priorities(i);
    max_priority_ = std::max(max_priority_, items_[slot].priority);
    sampler_->Set(slot, items_[slot].priority);
    ack.set_updated(ack.updated() + 1);
  }
  priority_updates_ += ack.updated();
  ignored_priority_keys_ += ack.ignored_keys();
  return ack;
}

double Table::BytesPerTransition() const {
  if (size() == 0) return 0;
  const uint64_t per_item =
      sizeof(Item) + 2 * frame_stack_ * sizeof(uint64_t) + 16;
  return static_cast<double>(frames_.stored_bytes() + size() * per_item) /
         static_cast<double>(size());
}

proto::ReplayStats Table::Stats() const {
  proto::ReplayStats s;
  s.set_size(size());
  s.set_capacity(options_.capacity);
  s.set_inserts(rate_limiter_.inserts());
  s.set_samples(rate_limiter_.samples());
  s.set_evictions(evictions_);
  s.set_frames(frames_.size());
  s.set_stored_bytes(static_cast<uint64_t>(BytesPerTransition() *
                                           static_cast<double>(size())));
  s.set_bytes_per_transition(BytesPerTransition());
  s.set_priority_updates(priority_updates_);
  s.set_ignored_priority_keys(ignored_priority_keys_);
  s.set_forgotten_streams(forgotten_streams_);
  for (const auto& [key, state] : streams_) {
    proto::ActorCounts* a = s.add_actors();
    a->set_actor_id(key.actor_id);
    a->set_incarnation(key.incarnation);
    a->set_chunks(state.chunks);
    a->set_transitions(state.transitions);
    a->set_duplicates(state.duplicates);
    a->set_next_sequence(state.next_sequence);
  }
  std::sort(s.mutable_actors()->begin(), s.mutable_actors()->end(),
            [](const proto::ActorCounts& a, const proto::ActorCounts& b) {
              return std::make_tuple(a.actor_id(), a.incarnation()) <
                     std::make_tuple(b.actor_id(), b.incarnation());
            });
  return s;
}

std::string SealCheckpointBody(const std::string& body) {
  char crc[4];
  PutU32LE(Crc32(body), crc);
  std::string out = body;
  out.append(kTrailerMagic, sizeof(kTrailerMagic));
  out.append(crc, 4);
  return out;
}

Status Table::SaveCheckpoint(const std::string& path) const {
  namespace pbio = google::protobuf::io;
  using google::protobuf::util::SerializeDelimitedToZeroCopyStream;
  XG_ASSIGN_OR_RETURN(std::unique_ptr<AtomicFile> file,
                      AtomicFile::Create(path));
  XG_RETURN_IF_ERROR(file->Append(kCheckpointMagic, sizeof(kCheckpointMagic)));
  Status write_error = Status::Ok();
  bool ok = true;
  {
    AppendStream sink(file.get(), &write_error);
    pbio::CopyingOutputStreamAdaptor out(&sink);
    proto::ReplayCheckpointHeader header;
    header.set_format_version(kCheckpointFormat);
    header.set_capacity(options_.capacity);
    header.set_frame_stack(frame_stack_);
    header.set_num_frames(frames_.size());
    header.set_num_items(size());
    header.set_next_key(next_key_);
    header.set_inserts(rate_limiter_.inserts());
    header.set_samples(rate_limiter_.samples());
    header.set_evictions(evictions_);
    header.set_max_priority(max_priority_);
    for (const auto& [key, state] : streams_) {
      proto::StreamState* s = header.add_streams();
      s->set_actor_id(key.actor_id);
      s->set_incarnation(key.incarnation);
      s->set_next_sequence(state.next_sequence);
      s->set_chunks(state.chunks);
      s->set_transitions(state.transitions);
      s->set_duplicates(state.duplicates);
    }
    ok = ok && SerializeDelimitedToZeroCopyStream(header, &out);
    for (const auto& [handle, stored] : frames_.frames()) {
      if (!ok) break;
      proto::ReplayCheckpointFrame record;
      record.set_handle(handle);
      record.set_actor_id(stored.stream.actor_id);
      record.set_incarnation(stored.stream.incarnation);
      *record.mutable_frame() = stored.frame;
      ok = SerializeDelimitedToZeroCopyStream(record, &out);
    }
    for (uint64_t key = oldest_key_; ok && key < next_key_; ++key) {
      const Item& item = items_[key % options_.capacity];
      proto::ReplayCheckpointItem record;
      record.set_key(item.key);
      for (uint32_t j = 0; j < frame_stack_; ++j) {
        record.add_obs_frame_handles(item.frames[j]);
        record.add_next_obs_frame_handles(item.frames[frame_stack_ + j]);
      }
      WriteItemFields(item, &record);
      record.set_priority(item.priority);
      record.set_times_sampled(item.times_sampled);
      ok = SerializeDelimitedToZeroCopyStream(record, &out);
    }
    ok = out.Flush() && ok;
  }
  XG_RETURN_IF_ERROR(write_error);
  if (!ok) return InternalError("serializing checkpoint " + path + " failed");
  // The trailer: every byte before it is covered by its CRC.
  char trailer[kTrailerBytes];
  std::memcpy(trailer, kTrailerMagic, sizeof(kTrailerMagic));
  PutU32LE(file->crc(), trailer + sizeof(kTrailerMagic));
  XG_RETURN_IF_ERROR(file->Append(trailer, sizeof(trailer)));
  return file->Commit();
}

Status Table::RestoreCheckpoint(const std::string& path) {
  namespace pbio = google::protobuf::io;
  using google::protobuf::util::ParseDelimitedFromZeroCopyStream;
  XG_CHECK(size() == 0 && frames_.size() == 0) << "restore into a used table";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return NotFoundError("cannot open checkpoint " + path);
  pbio::FileInputStream file(fd);
  file.SetCloseOnDelete(true);
  XG_ASSIGN_OR_RETURN(const CheckpointExtent extent, ScanCheckpoint(fd, path));
  char magic[sizeof(kCheckpointMagic)];
  const bool magic_ok =
      ::read(fd, magic, sizeof(magic)) == static_cast<ssize_t>(sizeof(magic)) &&
      std::memcmp(magic, kCheckpointMagic, sizeof(magic)) == 0;
  if (!magic_ok) return DataLossError(path + " is not a replay checkpoint");
  // The records may use exactly the bytes between the magic and the
  // trailer.
  pbio::LimitingInputStream in(&file,
                               static_cast<int64_t>(extent.record_bytes));
  auto truncated = [&](const std::string& what) {
    return DataLossError(path + ": truncated or corrupt at " + what);
  };
  proto::ReplayCheckpointHeader header;
  bool eof = false;
  if (!ParseDelimitedFromZeroCopyStream(&header, &in, &eof)) {
    return truncated("the header");
  }
  // Format 1 (before the trailer) is still read; format 2 must be sealed.
  const bool unsealed_v1 = header.format_version() == 1 && !extent.sealed;
  if (header.format_version() == kCheckpointFormat && !extent.sealed) {
    return DataLossError(path +
                         ": no checksum trailer (a truncated checkpoint)");
  }
  if (header.format_version() != kCheckpointFormat && !unsealed_v1) {
    return FailedPreconditionError(path + ": format version " +
                                   std::to_string(header.format_version()));
  }
  if (header.frame_stack() != frame_stack_) {
    return FailedPreconditionError(
        path + ": frame_stack " + std::to_string(header.frame_stack()) +
        " != configured " + std::to_string(frame_stack_));
  }
  if (header.num_items() > options_.capacity ||
      header.num_items() > header.next_key()) {
    return FailedPreconditionError(
        path + ": " + std::to_string(header.num_items()) +
        " items do not fit capacity " + std::to_string(options_.capacity));
  }
  for (uint64_t i = 0; i < header.num_frames(); ++i) {
    proto::ReplayCheckpointFrame record;
    if (!ParseDelimitedFromZeroCopyStream(&record, &in, &eof)) {
      return truncated("frame " + std::to_string(i));
    }
    if (record.handle() == 0 || frames_.frames().count(record.handle()) != 0) {
      return DataLossError(path + ": bad frame handle " +
                           std::to_string(record.handle()));
    }
    XG_RETURN_IF_ERROR(
        transport::ValidateFrameHeader(record.frame(), frame_size_, frame_size_)
            .WithContext(path));
    frames_.InsertWithHandle(record.handle(),
                             {record.actor_id(), record.incarnation()},
                             record.frame());
  }
  oldest_key_ = next_key_ = header.next_key() - header.num_items();
  for (uint64_t i = 0; i < header.num_items(); ++i) {
    proto::ReplayCheckpointItem record;
    if (!ParseDelimitedFromZeroCopyStream(&record, &in, &eof)) {
      return truncated("item " + std::to_string(i));
    }
    if (record.key() != next_key_ ||
        static_cast<uint32_t>(record.obs_frame_handles_size()) !=
            frame_stack_ ||
        static_cast<uint32_t>(record.next_obs_frame_handles_size()) !=
            frame_stack_ ||
        record.action() >= num_actions_ || !std::isfinite(record.priority()) ||
        record.priority() < 0) {
      return DataLossError(path + ": inconsistent item " + std::to_string(i));
    }
    Item item;
    for (const auto* handles :
         {&record.obs_frame_handles(), &record.next_obs_frame_handles()}) {
      for (uint64_t h : *handles) {
        if (frames_.frames().count(h) == 0) {
          return DataLossError(path + ": item " + std::to_string(i) +
                               " refers to missing frame " + std::to_string(h));
        }
        frames_.Ref(h);
        item.frames.push_back(h);
      }
    }
    if ((record.has_lap_left() && !IsLapFraction(record.lap_left())) ||
        (record.has_next_lap_left() &&
         !IsLapFraction(record.next_lap_left()))) {
      return DataLossError(path + ": item " + std::to_string(i) +
                           " has lap_left outside [0, 1]");
    }
    ReadItemFields(record, &item);
    item.actor_id = record.actor_id();
    item.priority = record.priority();
    item.times_sampled = record.times_sampled();
    Append(std::move(item));
  }
  if (in.ByteCount() != static_cast<int64_t>(extent.record_bytes)) {
    return DataLossError(
        path + ": " +
        std::to_string(static_cast<int64_t>(extent.record_bytes) -
                       in.ByteCount()) +
        " bytes after the last item");
  }
  // Frames no restored item refers to are dropped.
  std::vector<uint64_t> unreferenced;
  for (const auto& [handle, stored] : frames_.frames()) {
    if (stored.refs == 0) unreferenced.push_back(handle);
  }
  for (uint64_t h : unreferenced) frames_.DropUnreferenced(h);
  for (const proto::StreamState& s : header.streams()) {
    if (streams_.size() >= kMaxStreams) ForgetOldestStream();
    streams_[{s.actor_id(), s.incarnation()}] = {
        s.next_sequence(), s.chunks(), s.transitions(), s.duplicates(),
        ++stream_clock_};
  }
  max_priority_ = std::max(1.0, header.max_priority());
  evictions_ = header.evictions();
  rate_limiter_.Restore(header.inserts(), header.samples());
  return Status::Ok();
}

}  // namespace xgdrl::replay
