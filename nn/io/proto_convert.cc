#include "nn/io/proto_convert.h"

#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace xgdrl::nn {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "NnTensor.raw is little-endian float32");

std::string ShapeString(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) {
    s += (i ? "," : "") + std::to_string(shape[i]);
  }
  return s + "]";
}

void TensorToProto(const std::string& name, const std::vector<int>& shape,
                   const float* values, int64_t n, TensorEncoding encoding,
                   proto::NnTensor* t) {
  t->set_name(name);
  for (int d : shape) t->add_shape(d);
  if (encoding == TensorEncoding::kRawBytes) {
    t->set_raw(reinterpret_cast<const char*>(values), n * sizeof(float));
  } else {
    t->mutable_data()->Add(values, values + n);
  }
}

// Matches the tensors of `tensors` to the network's parameters and copies
// them into out (num_params floats, parameter order). `what` names the
// tensor list in messages ("weights", "adam.m").
Status ReadTensors(
    const google::protobuf::RepeatedPtrField<proto::NnTensor>& tensors,
    const Network& net, const char* what, std::vector<float>* out) {
  std::map<std::string, const proto::NnTensor*> by_name;
  for (const proto::NnTensor& t : tensors) {
    if (!by_name.emplace(t.name(), &t).second) {
      return InvalidArgumentError(std::string(what) + ": duplicate tensor '" +
                                  t.name() + "'");
    }
  }
  out->assign(net.num_params(), 0.0f);
  int64_t offset = 0;
  for (const ParamView<float>& p : net.params()) {
    auto it = by_name.find(p.name);
    if (it == by_name.end()) {
      return InvalidArgumentError(std::string(what) + ": missing tensor '" +
                                  p.name + "'");
    }
    const proto::NnTensor& t = *it->second;
    std::vector<int64_t> want(p.shape.begin(), p.shape.end());
    std::vector<int64_t> got(t.shape().begin(), t.shape().end());
    if (got != want) {
      return InvalidArgumentError(std::string(what) + ": tensor '" + p.name +
                                  "' has shape " + ShapeString(got) +
                                  ", the network expects " + ShapeString(want));
    }
    float* dst = out->data() + offset;
    if (!t.raw().empty() && t.data_size() > 0) {
      return DataLossError(std::string(what) + ": tensor '" + p.name +
                           "' sets both data and raw");
    }
    if (!t.raw().empty()) {
      if (static_cast<int64_t>(t.raw().size()) !=
          p.size * static_cast<int64_t>(sizeof(float))) {
        return DataLossError(std::string(what) + ": tensor '" + p.name +
                             "' has " + std::to_string(t.raw().size()) +
                             " raw bytes, expected " +
                             std::to_string(p.size * sizeof(float)));
      }
      std::memcpy(dst, t.raw().data(), t.raw().size());
    } else {
      if (t.data_size() != p.size) {
        return DataLossError(std::string(what) + ": tensor '" + p.name +
                             "' has " + std::to_string(t.data_size()) +
                             " values, expected " + std::to_string(p.size));
      }
      std::copy(t.data().begin(), t.data().end(), dst);
    }
    offset += p.size;
    by_name.erase(it);
  }
  if (!by_name.empty()) {
    return InvalidArgumentError(std::string(what) + ": unexpected tensor '" +
                                by_name.begin()->first + "'");
  }
  return Status::Ok();
}

Status CheckVersion(uint32_t version, const char* what) {
  if (version != kNnFormatVersion) {
    return FailedPreconditionError(
        std::string(what) + " has format_version " + std::to_string(version) +
        ", this build reads " + std::to_string(kNnFormatVersion));
  }
  return Status::Ok();
}

}  // namespace

proto::NnArchitecture ArchitectureToProto(const NetConfig& c) {
  proto::NnArchitecture a;
  a.set_in_channels(c.in_channels);
  a.set_in_size(c.in_size);
  for (const ConvSpec& conv : c.convs) {
    proto::NnConv* out = a.add_convs();
    out->set_filters(conv.filters);
    out->set_kernel(conv.kernel);
    out->set_stride(conv.stride);
    out->set_pool(conv.pool);
  }
  a.set_extra_inputs(c.extra_inputs);
  a.set_extras_to_head(c.extras_to_head);
  a.set_hidden(c.hidden);
  a.set_num_actions(c.num_actions);
  a.set_head(c.head == HeadKind::kLinear ? proto::NN_HEAD_LINEAR
                                         : proto::NN_HEAD_SIGMOID);
  a.set_dueling(c.dueling);
  return a;
}

StatusOr<NetConfig> ArchitectureFromProto(const proto::NnArchitecture& a) {
  NetConfig c;
  auto narrow = [](uint32_t v) {
    return v > (1u << 20) ? -1 : static_cast<int>(v);  // absurd -> invalid
  };
  c.in_channels = narrow(a.in_channels());
  c.in_size = narrow(a.in_size());
  c.convs.clear();
  if (a.convs_size() == 0) {  // the two-conv form of older files
    c.convs.push_back({narrow(a.conv1_filters()), narrow(a.conv1_kernel()),
                       narrow(a.conv1_stride()), true});
    c.convs.push_back({narrow(a.conv2_filters()), narrow(a.conv2_kernel()),
                       narrow(a.conv2_stride()), true});
  } else if (a.convs_size() > 8) {
    return InvalidArgumentError("architecture has " +
                                std::to_string(a.convs_size()) +
                                " convolutions (at most 8)");
  }
  for (const proto::NnConv& conv : a.convs()) {
    c.convs.push_back({narrow(conv.filters()), narrow(conv.kernel()),
                       narrow(conv.stride()), conv.pool()});
  }
  c.extra_inputs = narrow(a.extra_inputs());
  c.extras_to_head = a.extras_to_head();
  c.hidden = narrow(a.hidden());
  c.num_actions = narrow(a.num_actions());
  switch (a.head()) {
    case proto::NN_HEAD_LINEAR:
      c.head = HeadKind::kLinear;
      break;
    case proto::NN_HEAD_SIGMOID:
      c.head = HeadKind::kSigmoid;
      break;
    default:
      return InvalidArgumentError("architecture has no valid head (" +
                                  std::to_string(a.head()) + ")");
  }
  c.dueling = a.dueling();
  XG_RETURN_IF_ERROR(ValidateNetConfig(c));
  return c;
}

proto::NnWeights WeightsToProto(const Network& net, TensorEncoding encoding,
                                uint64_t version) {
  proto::NnWeights w;
  w.set_format_version(kNnFormatVersion);
  *w.mutable_architecture() = ArchitectureToProto(net.config());
  w.set_version(version);
  for (const ParamView<float>& p : net.params()) {
    TensorToProto(p.name, p.shape, p.value, p.size, encoding, w.add_tensors());
  }
  return w;
}

Status WeightsFromProto(const proto::NnWeights& w, Network* net) {
  XG_RETURN_IF_ERROR(CheckVersion(w.format_version(), "weights"));
  XG_ASSIGN_OR_RETURN(NetConfig config,
                      ArchitectureFromProto(w.architecture()));
  if (config != net->config()) {
    return FailedPreconditionError("architecture mismatch: weights are for " +
                                   config.ToString() + ", the network is " +
                                   net->config().ToString());
  }
  std::vector<float> values;
  XG_RETURN_IF_ERROR(ReadTensors(w.tensors(), *net, "weights", &values));
  std::copy(values.begin(), values.end(), net->flat_params().data());
  return Status::Ok();
}

StatusOr<std::unique_ptr<Network>> NetworkFromProto(const proto::NnWeights& w) {
  XG_RETURN_IF_ERROR(CheckVersion(w.format_version(), "weights"));
  XG_ASSIGN_OR_RETURN(NetConfig config,
                      ArchitectureFromProto(w.architecture()));
  XG_ASSIGN_OR_RETURN(std::unique_ptr<Network> net,
                      Network::Create(config, /*seed=*/0));
  XG_RETURN_IF_ERROR(WeightsFromProto(w, net.get()));
  return net;
}

proto::NnCheckpoint CheckpointToProto(const Network& net, const Adam& adam,
                                      TensorEncoding encoding) {
  proto::NnCheckpoint c;
  c.set_format_version(kNnFormatVersion);
  *c.mutable_weights() = WeightsToProto(net, encoding);
  proto::NnAdamState* a = c.mutable_adam();
  a->set_step(adam.step());
  a->set_learning_rate(adam.config().learning_rate);
  a->set_beta1(adam.config().beta1);
  a->set_beta2(adam.config().beta2);
  a->set_epsilon(adam.config().epsilon);
  for (const ParamView<float>& p : net.params()) {
    auto it = adam.moments().find(p.name);
    // Before the first step there are no moments: store zeros.
    std::vector<float> zero;
    const float* m = nullptr;
    const float* v = nullptr;
    if (it != adam.moments().end()) {
      m = it->second.m.data();
      v = it->second.v.data();
    } else {
      zero.assign(p.size, 0.0f);
      m = v = zero.data();
    }
    TensorToProto(p.name, p.shape, m, p.size, encoding, a->add_m());
    TensorToProto(p.name, p.shape, v, p.size, encoding, a->add_v());
  }
  return c;
}

Status CheckpointFromProto(const proto::NnCheckpoint& c, Network* net,
                           Adam* adam) {
  XG_RETURN_IF_ERROR(CheckVersion(c.format_version(), "checkpoint"));
  if (!c.has_weights() || !c.has_adam()) {
    return DataLossError("checkpoint lacks weights or adam state");
  }
  XG_RETURN_IF_ERROR(CheckVersion(c.weights().format_version(), "weights"));
  XG_ASSIGN_OR_RETURN(NetConfig config,
                      ArchitectureFromProto(c.weights().architecture()));
  if (config != net->config()) {
    return FailedPreconditionError("architecture mismatch: checkpoint is for " +
                                   config.ToString() + ", the network is " +
                                   net->config().ToString());
  }
  std::vector<float> values, m, v;
  XG_RETURN_IF_ERROR(
      ReadTensors(c.weights().tensors(), *net, "weights", &values));
  XG_RETURN_IF_ERROR(ReadTensors(c.adam().m(), *net, "adam.m", &m));
  XG_RETURN_IF_ERROR(ReadTensors(c.adam().v(), *net, "adam.v", &v));
  std::map<std::string, Adam::Moments> moments;
  int64_t offset = 0;
  for (const ParamView<float>& p : net->params()) {
    Adam::Moments& mom = moments[p.name];
    mom.m.assign(m.begin() + offset, m.begin() + offset + p.size);
    mom.v.assign(v.begin() + offset, v.begin() + offset + p.size);
    offset += p.size;
  }
  XG_RETURN_IF_ERROR(adam->Restore(c.adam().step(), std::move(moments)));
  std::copy(values.begin(), values.end(), net->flat_params().data());
  return Status::Ok();
}

}  // namespace xgdrl::nn
