#include "client/agents/model_export.h"

#include <onnx/checker.h>
#include <onnx/onnx_pb.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>

namespace mcsweep {
namespace {

// --- ONNX --------------------------------------------------------------------------------

using onnx::TensorProto;

void AddFloats(onnx::GraphProto* g, const std::string& name, const std::vector<int64_t>& dims,
               const std::vector<float>& values) {
  TensorProto* t = g->add_initializer();
  t->set_name(name);
  t->set_data_type(TensorProto::FLOAT);
  for (const int64_t d : dims) t->add_dims(d);
  for (const float v : values) t->add_float_data(v);
}

onnx::NodeProto* AddNode(onnx::GraphProto* g, const std::string& op,
                         const std::vector<std::string>& inputs, const std::string& output) {
  onnx::NodeProto* n = g->add_node();
  n->set_op_type(op);
  n->set_name(output);
  for (const std::string& in : inputs) n->add_input(in);
  n->add_output(output);
  return n;
}

void IntAttribute(onnx::NodeProto* n, const std::string& name, int64_t value) {
  onnx::AttributeProto* a = n->add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::INT);
  a->set_i(value);
}

void FloatAttribute(onnx::NodeProto* n, const std::string& name, float value) {
  onnx::AttributeProto* a = n->add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::FLOAT);
  a->set_f(value);
}

void Declare(onnx::ValueInfoProto* v, const std::string& name, int type, int64_t columns) {
  v->set_name(name);
  onnx::TypeProto_Tensor* t = v->mutable_type()->mutable_tensor_type();
  t->set_elem_type(type);
  t->mutable_shape()->add_dim()->set_dim_param("N");
  t->mutable_shape()->add_dim()->set_dim_value(columns);
}

// The network's layers from `input`; returns the name of its output.
std::string AddNetwork(onnx::GraphProto* g, const std::string& name,
                       const std::vector<DenseLayer>& layers, const std::string& input) {
  std::string x = input;
  for (size_t l = 0; l < layers.size(); ++l) {
    const DenseLayer& d = layers[l];
    const std::string prefix = name + "." + std::to_string(l);
    AddFloats(g, prefix + ".weight", {d.outputs, d.inputs}, d.weights);
    AddFloats(g, prefix + ".bias", {d.outputs}, d.bias);
    onnx::NodeProto* gemm =
        AddNode(g, "Gemm", {x, prefix + ".weight", prefix + ".bias"}, prefix + ".linear");
    IntAttribute(gemm, "transB", 1);
    x = prefix + ".linear";
    if (d.activation == Activation::kRelu) {
      AddNode(g, "Relu", {x}, prefix + ".relu");
      x = prefix + ".relu";
    } else if (d.activation == Activation::kElu) {
      FloatAttribute(AddNode(g, "Elu", {x}, prefix + ".elu"), "alpha", 1.0f);
      x = prefix + ".elu";
    }
  }
  return x;
}

// --- npz ---------------------------------------------------------------------------------

// One .npy file: the format's version 1.0 header (padded to 64 bytes), then the data.
std::string Npy(const std::string& descr, const std::vector<int64_t>& shape, const void* data,
                size_t bytes) {
  std::string dims;
  for (const int64_t d : shape) dims += std::to_string(d) + ",";
  if (shape.size() > 1) dims.pop_back();
  std::string header =
      "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" + dims + "), }";
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>(header.size() >> 8);
  out += header;
  out.append(static_cast<const char*>(data), bytes);
  return out;
}

void Le16(std::string* out, uint32_t v) {
  out->push_back(static_cast<char>(v & 0xff));
  out->push_back(static_cast<char>((v >> 8) & 0xff));
}
void Le32(std::string* out, uint32_t v) {
  Le16(out, v & 0xffff);
  Le16(out, v >> 16);
}

// A zip archive of stored (uncompressed) members, as numpy.savez writes one.
class Zip {
 public:
  void Add(const std::string& name, const std::string& data) {
    const uint32_t crc = static_cast<uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size())));
    std::string header;
    Le32(&header, 0x04034b50);
    Le16(&header, 20);    // version needed
    Le16(&header, 0);     // flags
    Le16(&header, 0);     // stored
    Le16(&header, 0);     // time
    Le16(&header, 0x21);  // date: 1980-01-01
    Le32(&header, crc);
    Le32(&header, static_cast<uint32_t>(data.size()));
    Le32(&header, static_cast<uint32_t>(data.size()));
    Le16(&header, static_cast<uint32_t>(name.size()));
    Le16(&header, 0);
    std::string central;
    Le32(&central, 0x02014b50);
    Le16(&central, 20);
    central += header.substr(4, 26);
    Le16(&central, 0);  // comment
    Le16(&central, 0);  // disk
    Le16(&central, 0);  // internal attributes
    Le32(&central, 0);  // external attributes
    Le32(&central, static_cast<uint32_t>(body_.size()));
    central_ += central + name;
    body_ += header + name + data;
    ++count_;
  }
  std::string Finish() const {
    std::string end;
    Le32(&end, 0x06054b50);
    Le16(&end, 0);
    Le16(&end, 0);
    Le16(&end, count_);
    Le16(&end, count_);
    Le32(&end, static_cast<uint32_t>(central_.size()));
    Le32(&end, static_cast<uint32_t>(body_.size()));
    Le16(&end, 0);
    return body_ + central_ + end;
  }

 private:
  std::string body_, central_;
  uint32_t count_ = 0;
};

void AddDoubles(Zip* z, const std::string& name, const std::vector<int64_t>& shape,
                const std::vector<double>& v) {
  z->Add(name + ".npy", Npy("<f8", shape, v.data(), v.size() * sizeof(double)));
}
void AddFloats(Zip* z, const std::string& name, const std::vector<int64_t>& shape,
               const std::vector<float>& v) {
  z->Add(name + ".npy", Npy("<f4", shape, v.data(), v.size() * sizeof(float)));
}
// An array of unicode strings, numpy's '<U' (UTF-32 little-endian, each padded with zeros to the
// longest): one string as a 0-d array (`shape` {}), several as [n].
void AddTexts(Zip* z, const std::string& name, const std::vector<int64_t>& shape,
              const std::vector<std::string>& texts) {
  size_t longest = 1;
  for (const std::string& t : texts) longest = std::max(longest, t.size());
  std::string utf32;
  for (const std::string& t : texts) {
    for (size_t i = 0; i < longest; ++i) {
      Le32(&utf32, i < t.size() ? static_cast<unsigned char>(t[i]) : 0u);
    }
  }
  z->Add(name + ".npy", Npy("<U" + std::to_string(longest), shape, utf32.data(), utf32.size()));
}
void AddText(Zip* z, const std::string& name, const std::string& text) {
  AddTexts(z, name, {}, {text});
}

const char* ActivationName(Activation a) {
  return a == Activation::kRelu ? "relu" : a == Activation::kElu ? "elu" : "identity";
}

}  // namespace

StatusOr<std::string> ToOnnx(const AgentModel& model) {
  const ModelParts parts = model.Parts();
  if (parts.networks.empty()) {
    return Status::InvalidArgument(std::string("a ") + std::string(model.algorithm()) +
                                   " model is a table, not a network: export it as npz");
  }
  onnx::ModelProto m;
  m.set_ir_version(onnx::IR_VERSION);
  m.set_producer_name("mcsweep");
  m.set_doc_string(std::string(model.algorithm()) + " agent for " +
                   std::string(model.environment()));
  onnx::OperatorSetIdProto* opset = m.add_opset_import();
  opset->set_domain("");
  opset->set_version(kOnnxOpset);
  onnx::GraphProto* g = m.mutable_graph();
  g->set_name(std::string(model.algorithm()));
  Declare(g->add_input(), "state", TensorProto::FLOAT, 2);
  std::string x = "state";
  if (parts.scaled_inputs) {
    AddFloats(
        g, "input_offset", {2},
        {static_cast<float>(parts.input_offset[0]), static_cast<float>(parts.input_offset[1])});
    AddFloats(
        g, "input_divisor", {2},
        {static_cast<float>(parts.input_divisor[0]), static_cast<float>(parts.input_divisor[1])});
    AddNode(g, "Add", {"state", "input_offset"}, "state.shifted");
    AddNode(g, "Div", {"state.shifted", "input_divisor"}, "state.scaled");
    x = "state.scaled";
  }
  if (model.algorithm() == "dqn") {
    const std::string q = AddNetwork(g, "q", parts.networks[0].second, x);
    AddNode(g, "Identity", {q}, "q");
    onnx::NodeProto* argmax = AddNode(g, "ArgMax", {"q"}, "action");
    IntAttribute(argmax, "axis", 1);
    IntAttribute(argmax, "keepdims", 1);
    Declare(g->add_output(), "q", TensorProto::FLOAT, 3);
    Declare(g->add_output(), "action", TensorProto::INT64, 1);
  } else {
    const std::string actor = AddNetwork(g, "actor", parts.networks[0].second, x);
    TensorProto* first = g->add_initializer();
    first->set_name("mean_index");
    first->set_data_type(TensorProto::INT64);
    first->add_dims(1);
    first->add_int64_data(0);
    IntAttribute(AddNode(g, "Gather", {actor, "mean_index"}, "mean"), "axis", 1);
    if (parts.action == "tanh") {
      AddNode(g, "Tanh", {"mean"}, "action");
    } else if (parts.action == "clip") {
      AddFloats(g, "action_low", {}, {-1.0f});
      AddFloats(g, "action_high", {}, {1.0f});
      AddNode(g, "Clip", {"mean", "action_low", "action_high"}, "action");
    } else {
      AddNode(g, "Identity", {"mean"}, "action");
    }
    const std::string critic = AddNetwork(g, "critic", parts.networks[1].second, x);
    AddNode(g, "Identity", {critic}, "value");
    Declare(g->add_output(), "action", TensorProto::FLOAT, 1);
    Declare(g->add_output(), "mean", TensorProto::FLOAT, 1);
    Declare(g->add_output(), "value", TensorProto::FLOAT, 1);
  }
  try {
    onnx::checker::check_model(m);
  } catch (const std::exception& e) {
    return Status::Internal(std::string("the ONNX graph fails ONNX's checker: ") + e.what());
  }
  return m.SerializeAsString();
}

std::string ToNpz(const AgentModel& model) {
  const ModelParts parts = model.Parts();
  Zip z;
  AddText(&z, "algorithm", std::string(model.algorithm()));
  AddText(&z, "environment", std::string(model.environment()));
  AddText(&z, "action", parts.action);
  if (parts.bins > 0) {
    const int64_t b = parts.bins;
    AddDoubles(&z, "q", {b, b, 3}, parts.q);
    std::vector<double> position_edges, velocity_edges;
    for (int64_t k = 0; k <= b; ++k) {
      position_edges.push_back(MountainCarBounds::kMinPosition + k / parts.position_scale);
      velocity_edges.push_back(-MountainCarBounds::kMaxSpeed + k / parts.velocity_scale);
    }
    AddDoubles(&z, "position_edges", {b + 1}, position_edges);
    AddDoubles(&z, "velocity_edges", {b + 1}, velocity_edges);
    AddDoubles(&z, "bin_scale", {2}, {parts.position_scale, parts.velocity_scale});
    AddDoubles(&z, "bin_low", {2},
               {MountainCarBounds::kMinPosition, -MountainCarBounds::kMaxSpeed});
    return z.Finish();
  }
  if (parts.scaled_inputs) {
    // float32, as the ONNX graph has them and the forward pass computes.
    AddFloats(&z, "input_offset", {2},
              {static_cast<float>(parts.input_offset[0]), static_cast<float>(parts.input_offset[1])});
    AddFloats(
        &z, "input_divisor", {2},
        {static_cast<float>(parts.input_divisor[0]), static_cast<float>(parts.input_divisor[1])});
  }
  for (const auto& [name, layers] : parts.networks) {
    std::vector<std::string> activations;
    for (size_t l = 0; l < layers.size(); ++l) {
      const DenseLayer& d = layers[l];
      const std::string prefix = name + "." + std::to_string(l);
      z.Add(prefix + ".weight.npy",
            Npy("<f4", {d.outputs, d.inputs}, d.weights.data(), d.weights.size() * sizeof(float)));
      z.Add(prefix + ".bias.npy",
            Npy("<f4", {d.outputs}, d.bias.data(), d.bias.size() * sizeof(float)));
      activations.emplace_back(ActivationName(d.activation));
    }
    AddTexts(&z, name + ".activations", {static_cast<int64_t>(activations.size())}, activations);
  }
  return z.Finish();
}

}  // namespace mcsweep
