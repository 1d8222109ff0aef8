#include "eval/closed_loop/flow_policy.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "stats/random.h"

namespace pcid::eval {
namespace {

// The decision's noise seed: the policy's seed mixed with every bit of the observation.
std::uint64_t DecisionSeed(std::uint64_t seed, const Eigen::Ref<const Eigen::VectorXd>& o,
                           const Eigen::Vector2d& g) {
  std::uint64_t s = stats::DeriveSeed(seed, {stats::Tag("flow_policy_decision")});
  const auto mix = [&s](double v) { s = stats::DeriveSeed(s, {std::bit_cast<std::uint64_t>(v)}); };
  for (Eigen::Index i = 0; i < o.size(); ++i) mix(o(i));
  mix(g(0));
  mix(g(1));
  return s;
}

// Each row's mean and standard deviation, floored at 1e-3 of the largest (and at 1e-9): a row
// that hardly varies (a high DCT coefficient of straight chunks) is not blown up to noise.
void MeanAndScale(const Eigen::MatrixXd& x, Eigen::VectorXd& mean, Eigen::VectorXd& scale) {
  mean = x.rowwise().mean();
  const Eigen::MatrixXd centred = x.colwise() - mean;
  scale =
      (centred.array().square().rowwise().sum() / static_cast<double>(x.cols())).sqrt().matrix();
  const double floor = std::max(1e-3 * scale.maxCoeff(), 1e-9);
  scale = scale.array().max(floor).matrix();
}

}  // namespace

Eigen::VectorXd FlowPolicyFeatures(const Eigen::Ref<const Eigen::VectorXd>& o,
                                   const Eigen::Vector2d& last_goal) {
  if (o.size() != 5) throw std::invalid_argument("the flow policy observes 5 numbers");
  const double c = std::cos(o(4)), s = std::sin(o(4));
  const double dx = o(0) - o(2), dy = o(1) - o(3);
  Eigen::VectorXd f(kFlowPolicyConditions);
  f << o(0), o(1), o(2), o(3), c, s, c * dx + s * dy, -s * dx + c * dy, last_goal(0) - o(0),
      last_goal(1) - o(1);
  return f;
}

namespace {

// Sample column `col` of episode `e`'s frame t: goal k's offset from the pusher at rows C k, C k +
// 1 and, in joint mode, state k + 1's offset from state t at rows C k + 2 .. C k + 6 (the angle's
// as the sum of its wrapped steps, so a wrapped or unwrapped angle column gives one offset).
void FrameSample(const Episode& e, Eigen::Index t, int chunk, bool joint,
                 Eigen::Ref<Eigen::VectorXd> x) {
  const int c = joint ? kFlowJointCoordinates : 2;
  const Eigen::Index last = e.frames() - 1;
  double angle = 0.0;
  for (int k = 0; k < chunk; ++k) {
    const Eigen::Index s = std::min<Eigen::Index>(t + k, last);
    x.segment(c * k, 2) = (e.a.row(s) - e.z.row(t).head<2>()).transpose();
    if (!joint) continue;
    const Eigen::Index next = std::min<Eigen::Index>(t + k + 1, last);
    angle += std::remainder(e.z(next, 4) - e.z(std::min<Eigen::Index>(t + k, last), 4), 2 * M_PI);
    x.segment(c * k + 2, 4) = (e.z.row(next).head<4>() - e.z.row(t).head<4>()).transpose();
    x(c * k + 6) = angle;
  }
}

}  // namespace

FlowPolicyData FlowPolicyTrainingData(const std::vector<Episode>& demonstrations, int chunk,
                                      bool mirrored, bool joint) {
  if (chunk < 1) throw std::invalid_argument("policy chunk must be >= 1");
  std::int64_t frames = 0;
  const std::vector<Episode> train =
      PolicyDemonstrations(demonstrations, mirrored, "the flow policy", &frames);
  FlowPolicyData d;
  d.conditions.resize(kFlowPolicyConditions, frames);
  d.samples.resize((joint ? kFlowJointCoordinates : 2) * chunk, frames);
  Eigen::Index col = 0;
  for (const Episode& e : train) {
    for (Eigen::Index t = 0; t < e.frames(); ++t, ++col) {
      const Eigen::Vector2d last = t > 0 ? Eigen::Vector2d(e.a.row(t - 1).transpose())
                                         : Eigen::Vector2d(e.z.row(t).head<2>());
      d.conditions.col(col) = FlowPolicyFeatures(e.z.row(t).transpose(), last);
      FrameSample(e, t, chunk, joint, d.samples.col(col));
    }
  }
  return d;
}

Eigen::MatrixXd ChunkBasis(int chunk, int coefficients) {
  if (coefficients < 1 || coefficients > chunk) {
    throw std::invalid_argument("the chunk basis needs 1 .. K coefficients");
  }
  Eigen::MatrixXd q(chunk, coefficients);
  for (int k = 0; k < chunk; ++k) {
    for (int j = 0; j < coefficients; ++j) {
      q(k, j) = std::sqrt((j ? 2.0 : 1.0) / chunk) * std::cos(M_PI * (k + 0.5) * j / chunk);
    }
  }
  return q;
}

Eigen::MatrixXd EncodeChunks(const FlowPolicyModel& model, const Eigen::MatrixXd& offsets) {
  if (model.coefficients == 0) return offsets;
  const Eigen::MatrixXd q = ChunkBasis(model.chunk, model.coefficients);
  const int b = model.coefficients, c = model.Coordinates();
  Eigen::MatrixXd out(c * b, offsets.cols());
  // Row C k + i of `offsets` is coordinate i at step k: the stride-C views are each coordinate
  // over k.
  for (Eigen::Index col = 0; col < offsets.cols(); ++col) {
    for (int i = 0; i < c; ++i) {
      const Eigen::Map<const Eigen::VectorXd, 0, Eigen::InnerStride<>> v(
          offsets.col(col).data() + i, model.chunk, Eigen::InnerStride<>(c));
      out.col(col).segment(i * b, b) = q.transpose() * v;
    }
  }
  return out;
}

Eigen::MatrixXd DecodeChunk(const FlowPolicyModel& model,
                            const Eigen::Ref<const Eigen::VectorXd>& x) {
  const int c = model.Coordinates();
  Eigen::MatrixXd out(model.chunk, c);
  if (model.coefficients == 0) {
    for (int k = 0; k < model.chunk; ++k) out.row(k) = x.segment(c * k, c).transpose();
    return out;
  }
  const Eigen::MatrixXd q = ChunkBasis(model.chunk, model.coefficients);
  const int b = model.coefficients;
  for (int i = 0; i < c; ++i) out.col(i) = q * x.segment(i * b, b);
  return out;
}

bool FlowPolicyModel::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = "flow policy: " + what;
    return false;
  };
  if (chunk < 1) return fail("chunk must be >= 1");
  if (coefficients < 0 || coefficients > chunk) return fail("coefficients must be in 0 .. K");
  if (steps < 1 || samples < 1) return fail("steps and samples must be >= 1");
  if (!(noise_scale > 0) || !std::isfinite(noise_scale)) return fail("noise_scale must be > 0");
  const predictors::MlpArchitecture& a = net.mlp.architecture();
  if (a.inputs != shape().Inputs() || a.outputs != shape().dims) {
    return fail("the network's inputs and outputs do not match the chunk");
  }
  if (static_cast<int>(net.theta.size()) != net.mlp.num_parameters()) {
    return fail("theta has the wrong number of parameters");
  }
  if (condition_mean.size() != kFlowPolicyConditions ||
      condition_scale.size() != kFlowPolicyConditions || sample_mean.size() != SampleDims() ||
      sample_scale.size() != SampleDims()) {
    return fail("the standardizations do not match the chunk");
  }
  if (!condition_mean.allFinite() || !sample_mean.allFinite() ||
      !(condition_scale.array() > 0).all() || !(sample_scale.array() > 0).all() ||
      !condition_scale.allFinite() || !sample_scale.allFinite()) {
    return fail("the standardizations must be finite with positive scales");
  }
  return true;
}

FlowPolicyData StandardizeFlowPolicyData(const FlowPolicyData& raw, FlowPolicyModel& model) {
  MeanAndScale(raw.conditions, model.condition_mean, model.condition_scale);
  MeanAndScale(raw.samples, model.sample_mean, model.sample_scale);
  FlowPolicyData out;
  out.conditions = ((raw.conditions.colwise() - model.condition_mean).array().colwise() /
                    model.condition_scale.array())
                       .matrix();
  out.samples =
      ((raw.samples.colwise() - model.sample_mean).array().colwise() / model.sample_scale.array())
          .matrix();
  return out;
}

namespace {

nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

Eigen::VectorXd VectorFromJson(const nlohmann::json& j) {
  const std::vector<double> v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

std::string FlowPolicyJson(const FlowPolicyModel& m) {
  nlohmann::json j;
  j["format"] = "pcid.flow_policy";
  j["version"] = 1;
  j["chunk"] = m.chunk;
  j["coefficients"] = m.coefficients;
  j["steps"] = m.steps;
  j["samples"] = m.samples;
  j["seed"] = m.seed;
  j["noise_scale"] = m.noise_scale;
  j["joint"] = m.joint;
  j["architecture"] = nlohmann::json::parse(ArchitectureJson(m.net.mlp.architecture()));
  j["theta"] = m.net.theta;
  j["condition_mean"] = VectorJson(m.condition_mean);
  j["condition_scale"] = VectorJson(m.condition_scale);
  j["sample_mean"] = VectorJson(m.sample_mean);
  j["sample_scale"] = VectorJson(m.sample_scale);
  return j.dump();
}

FlowPolicyModel ParseFlowPolicyJson(const std::string& text, const std::string& where) {
  FlowPolicyModel m;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j.at("format") != "pcid.flow_policy" || j.at("version") != 1) {
      throw std::invalid_argument("not a pcid.flow_policy of version 1");
    }
    m.chunk = j.at("chunk").get<int>();
    m.coefficients = j.at("coefficients").get<int>();
    m.steps = j.at("steps").get<int>();
    m.samples = j.at("samples").get<int>();
    m.seed = j.at("seed").get<std::uint64_t>();
    m.noise_scale = j.at("noise_scale").get<double>();
    m.joint = j.value("joint", false);
    m.net.mlp = predictors::Mlp(ParseArchitectureJson(j.at("architecture").dump()));
    m.net.theta = j.at("theta").get<std::vector<double>>();
    m.condition_mean = VectorFromJson(j.at("condition_mean"));
    m.condition_scale = VectorFromJson(j.at("condition_scale"));
    m.sample_mean = VectorFromJson(j.at("sample_mean"));
    m.sample_scale = VectorFromJson(j.at("sample_scale"));
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(where + ": " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": " + e.what());
  }
  std::string error;
  if (!m.IsValid(&error)) throw std::invalid_argument(where + ": " + error);
  return m;
}

FlowChunkPolicy::FlowChunkPolicy(FlowPolicyModel model) : model_(std::move(model)) {
  std::string error;
  if (!model_.IsValid(&error)) throw std::invalid_argument(error);
}

FlowDecision FlowChunkPolicy::Sample(const Eigen::Ref<const Eigen::VectorXd>& observation,
                                     const Eigen::Vector2d& last_goal, int samples) const {
  if (samples < 1) throw std::invalid_argument("the flow policy draws at least one sample");
  const Eigen::VectorXd c =
      ((FlowPolicyFeatures(observation, last_goal) - model_.condition_mean).array() /
       model_.condition_scale.array())
          .matrix();
  const int dims = model_.SampleDims();
  Eigen::MatrixXd x(dims, samples);
  stats::Rng rng(DecisionSeed(model_.seed, observation, last_goal));
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    for (int d = 0; d < dims; ++d) x(d, j) = model_.noise_scale * rng.Normal();
  }
  // One sampler per call: a decision is rare next to its network calls, and calls may overlap.
  const predictors::FlowSampler sampler(&model_.net.mlp, model_.shape(), model_.steps);
  sampler.Sample(model_.net.theta.data(), c, x);
  FlowDecision out;
  for (int j = 0; j < samples; ++j) {
    const Eigen::VectorXd sample =
        model_.sample_mean.array() + model_.sample_scale.array() * x.col(j).array();
    const Eigen::MatrixXd decoded = DecodeChunk(model_, sample);
    Eigen::MatrixXd chunk = decoded.leftCols<2>();
    chunk.rowwise() += observation.head<2>().transpose();
    out.commands.push_back(std::move(chunk));
    if (!model_.joint) continue;
    Eigen::MatrixXd states(model_.chunk + 1, 5);
    states.row(0) = observation.transpose();
    states.bottomRows(model_.chunk) = decoded.rightCols<5>();
    states.bottomRows(model_.chunk).rowwise() += observation.transpose();
    out.states.push_back(std::move(states));
  }
  return out;
}

std::vector<Eigen::MatrixXd> FlowChunkPolicy::SampleChunks(
    const Eigen::Ref<const Eigen::VectorXd>& observation, const Eigen::Vector2d& last_goal,
    int samples) const {
  return Sample(observation, last_goal, samples).commands;
}

PolicyProposal FlowChunkPolicy::ProposeChunk(
    const Eigen::Ref<const Eigen::MatrixXd>& history) const {
  return ProposeAfter(history, std::nullopt);
}

PolicyProposal FlowChunkPolicy::ProposeAfter(
    const Eigen::Ref<const Eigen::MatrixXd>& history,
    const std::optional<Eigen::Vector2d>& last_command) const {
  if (history.rows() < 1) throw std::invalid_argument("the policy needs an observation");
  const Eigen::VectorXd o = history.bottomRows(1).transpose();
  const Eigen::Vector2d g = last_command ? *last_command : Eigen::Vector2d(o.head<2>());
  FlowDecision d = Sample(o, g, model_.samples);
  PolicyProposal p{d.commands.front(), std::nullopt, {}};
  if (model_.joint) p.states = std::move(d.states.front());
  if (d.commands.size() > 1) p.samples = std::move(d.commands);
  return p;
}

}  // namespace pcid::eval
