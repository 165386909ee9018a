#include "core/material.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "core/sampling.h"

namespace fdof {
namespace {

constexpr double kPi = std::numbers::pi;

const ShadingFrame kZUp{glm::vec3(0, 0, 1), glm::vec3(1, 0, 0), glm::vec3(0, 1, 0)};

glm::vec3 spherical(double cos_theta, double phi) {
  const double s = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
  return glm::vec3(float(s * std::cos(phi)), float(s * std::sin(phi)), float(cos_theta));
}
glm::vec3 at_theta_deg(double theta_deg) { return spherical(std::cos(theta_deg * kPi / 180.0), 0.0); }
glm::vec3 to_world(const ShadingFrame& f, glm::vec3 v) { return v.x * f.t + v.y * f.b + v.z * f.n; }

Bsdf make(glm::vec3 diffuse, glm::vec3 f0, float alpha) {
  Bsdf b;
  b.diffuse = diffuse;
  b.f0 = f0;
  b.alpha = alpha;
  return b;
}

// Midpoint rule over the upper hemisphere in (cos theta, phi), where d(omega) = d(mu) d(phi).
template <class F>
double integrate_hemisphere(F f, int n_mu, int n_phi) {
  double sum = 0.0;
  for (int i = 0; i < n_mu; ++i) {
    const double mu = (i + 0.5) / n_mu;
    for (int j = 0; j < n_phi; ++j) sum += f(spherical(mu, 2.0 * kPi * (j + 0.5) / n_phi));
  }
  return sum * (2.0 * kPi) / (double(n_mu) * n_phi);
}

double albedo_grid(const Bsdf& b, glm::vec3 wo, int n_mu = 512, int n_phi = 1024) {
  return integrate_hemisphere([&](glm::vec3 wi) { return double(luminance(eval_bsdf_cos(b, kZUp, wo, wi))); },
                              n_mu, n_phi);
}

struct McEstimate {
  double albedo = 0.0;       // E[luminance(weight)], failed samples count as 0
  double valid = 0.0;        // fraction of valid samples
};
McEstimate albedo_sampled(const Bsdf& b, glm::vec3 wo, uint32_t n, uint64_t seed) {
  McEstimate e;
  Rng rng(seed);
  for (uint32_t i = 0; i < n; ++i) {
    const glm::vec2 u(sobol_owen(i, 0, seed), sobol_owen(i, 1, seed));
    const BsdfSample s = sample_bsdf(b, kZUp, wo, u, rng.next_float());
    if (!s.valid()) continue;
    e.albedo += luminance(s.weight);
    e.valid += 1.0;
  }
  e.albedo /= n;
  e.valid /= n;
  return e;
}

// An estimator that shares nothing with sample_bsdf: half-vectors from the classic GGX
// distribution D(h) cos(theta_h) (Walter et al. 2007) mixed 50/50 with cosine directions.
// Returns E[g(wi) / q(wi)] for g = luminance(eval_bsdf_cos) or g = pdf_bsdf.
struct ProposalEstimate {
  double albedo = 0.0;
  double pdf_integral = 0.0;
};
ProposalEstimate proposal_estimate(const Bsdf& b, glm::vec3 wo, uint32_t n, uint64_t seed) {
  const double a = std::clamp(double(b.alpha), double(kMinGgxAlpha), 1.0);
  const double a2 = a * a;
  auto d_ggx = [&](double cos_h) {
    const double c2 = cos_h * cos_h;
    const double t = c2 * (a2 - 1.0) + 1.0;
    return a2 / (kPi * t * t);
  };
  ProposalEstimate e;
  Rng rng(seed);
  for (uint32_t i = 0; i < n; ++i) {
    const double u1 = sobol_owen(i, 0, seed), u2 = sobol_owen(i, 1, seed);
    glm::vec3 wi;
    if (rng.next_float() < 0.5f) {
      const double tan2 = a2 * u1 / std::max(1e-300, 1.0 - u1);
      const double cos_h = 1.0 / std::sqrt(1.0 + tan2);
      const glm::vec3 h = spherical(cos_h, 2.0 * kPi * u2);
      wi = 2.0f * glm::dot(wo, h) * h - wo;
    } else {
      wi = square_to_cosine_hemisphere(glm::vec2(float(u1), float(u2)));
    }
    if (!(wi.z > 0.0f)) continue;
    const glm::dvec3 hd = glm::normalize(glm::dvec3(wo) + glm::dvec3(wi));
    const double q_spec = d_ggx(hd.z) * hd.z / (4.0 * std::abs(glm::dot(glm::dvec3(wo), hd)));
    const double q = 0.5 * q_spec + 0.5 * wi.z / kPi;
    e.albedo += luminance(eval_bsdf_cos(b, kZUp, wo, wi)) / q;
    e.pdf_integral += pdf_bsdf(b, kZUp, wo, wi) / q;
  }
  e.albedo /= n;
  e.pdf_integral /= n;
  return e;
}

glm::vec3 random_unit(Rng& rng) { return square_to_uniform_sphere({rng.next_float(), rng.next_float()}); }
glm::vec3 random_upper(Rng& rng) {
  glm::vec3 v = random_unit(rng);
  v.z = std::abs(v.z);
  return v;
}

TEST(Frame, OrthonormalAndRightHanded) {
  Rng rng(1);
  std::vector<glm::vec3> normals = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}};
  for (int i = 0; i < 10000; ++i) normals.push_back(random_unit(rng));
  normals.push_back(glm::normalize(glm::vec3(1e-4f, 0, -1)));
  for (glm::vec3 n : normals) {
    const ShadingFrame f = make_frame(n);
    ASSERT_NEAR(glm::length(f.t), 1.0f, 1e-5f);
    ASSERT_NEAR(glm::length(f.b), 1.0f, 1e-5f);
    ASSERT_NEAR(glm::dot(f.t, n), 0.0f, 1e-5f);
    ASSERT_NEAR(glm::dot(f.b, n), 0.0f, 1e-5f);
    ASSERT_NEAR(glm::dot(f.t, f.b), 0.0f, 1e-5f);
    ASSERT_NEAR(glm::length(glm::cross(n, f.t) - f.b), 0.0f, 1e-5f);
    EXPECT_EQ(f.n, n);
  }
}

TEST(Frame, TangentHintAndFallback) {
  Rng rng(2);
  for (int i = 0; i < 10000; ++i) {
    const glm::vec3 n = random_unit(rng);
    const glm::vec3 hint = random_unit(rng) * (0.01f + 100.0f * rng.next_float());
    const glm::vec3 proj = hint - n * glm::dot(n, hint);
    if (glm::length(proj) < 1e-3f * glm::length(hint)) continue;
    const ShadingFrame f = make_frame(n, hint);
    ASSERT_NEAR(glm::length(f.t - glm::normalize(proj)), 0.0f, 1e-4f);
    ASSERT_NEAR(glm::dot(f.t, n), 0.0f, 1e-6f);
    ASSERT_NEAR(glm::length(f.t), 1.0f, 1e-6f);
    ASSERT_NEAR(glm::length(glm::cross(n, f.t) - f.b), 0.0f, 1e-5f);
  }
  // Nearly parallel hint: still orthogonal after the second Gram-Schmidt pass.
  const glm::vec3 n = glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f));
  const ShadingFrame near = make_frame(n, n + glm::vec3(2e-4f, 0.0f, 0.0f));
  EXPECT_NEAR(glm::dot(near.t, n), 0.0f, 1e-6f);
  // Degenerate hints fall back to the Duff frame.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (glm::vec3 bad : {glm::vec3(0.0f), n, -3.0f * n, glm::vec3(nan, 0, 0), glm::vec3(INFINITY, 1, 0)}) {
    const ShadingFrame f = make_frame(n, bad);
    const ShadingFrame d = make_frame(n);
    EXPECT_EQ(f.t, d.t);
    EXPECT_EQ(f.b, d.b);
  }
}

TEST(MakeBsdf, MetallicRoughnessAndSpecularGlossy) {
  Material m;
  Bsdf b = make_bsdf(m, glm::vec3(0.5f, 0.25f, 1.0f), 0.0f, 0.5f);
  EXPECT_EQ(b.diffuse, glm::vec3(0.5f, 0.25f, 1.0f));
  EXPECT_EQ(b.f0, glm::vec3(0.04f));
  EXPECT_FLOAT_EQ(b.alpha, 0.25f);
  b = make_bsdf(m, glm::vec3(0.5f, 0.25f, 1.0f), 1.0f, 0.0f);
  EXPECT_EQ(b.diffuse, glm::vec3(0.0f));
  EXPECT_EQ(b.f0, glm::vec3(0.5f, 0.25f, 1.0f));
  EXPECT_FLOAT_EQ(b.alpha, kMinGgxAlpha);
  b = make_bsdf(m, glm::vec3(1.0f), 0.25f, 1.0f);
  EXPECT_NEAR(b.diffuse.x, 0.75f, 1e-6f);
  EXPECT_NEAR(b.f0.x, 0.04f * 0.75f + 0.25f, 1e-6f);
  // Out of range and non-finite inputs.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  b = make_bsdf(m, glm::vec3(2.0f, -1.0f, nan), nan, nan);
  EXPECT_EQ(b.diffuse, glm::vec3(1.0f, 0.0f, 0.0f));
  EXPECT_EQ(b.f0, glm::vec3(0.04f));
  EXPECT_FLOAT_EQ(b.alpha, 1.0f);
  b = make_bsdf(m, glm::vec3(0.5f), INFINITY, -INFINITY);
  EXPECT_EQ(b.diffuse, glm::vec3(0.5f));
  EXPECT_FLOAT_EQ(b.alpha, 1.0f);
  b = make_bsdf(m, glm::vec3(0.5f), 0.0f, -3.0f);
  EXPECT_FLOAT_EQ(b.alpha, kMinGgxAlpha);

  Material obj;
  obj.model = MaterialModel::specular_glossy;
  obj.specular_color = glm::vec3(0.2f, 0.3f, 1.5f);
  obj.phong_exponent = 98.0f;
  b = make_bsdf(obj, glm::vec3(0.6f), 1.0f, 0.0f);  // metallic and roughness do not apply
  EXPECT_EQ(b.diffuse, glm::vec3(0.6f));
  EXPECT_EQ(b.f0, glm::vec3(0.2f, 0.3f, 1.0f));
  EXPECT_NEAR(b.alpha, std::sqrt(2.0f / 100.0f), 1e-6f);
  obj.phong_exponent = 1e30f;
  EXPECT_FLOAT_EQ(make_bsdf(obj, glm::vec3(0.6f), 0, 0).alpha, kMinGgxAlpha);
  obj.phong_exponent = 0.0f;
  EXPECT_FLOAT_EQ(make_bsdf(obj, glm::vec3(0.6f), 0, 0).alpha, 1.0f);

  EXPECT_FLOAT_EQ(phong_exponent_to_alpha(0.0f), 1.0f);
  EXPECT_FLOAT_EQ(phong_exponent_to_alpha(2.0f), std::sqrt(0.5f));
  for (float ns : {1e10f, 1e30f, 3e38f, INFINITY, -7.0f, nan}) {
    const float a = phong_exponent_to_alpha(ns);
    EXPECT_TRUE(std::isfinite(a)) << ns;
    EXPECT_GE(a, 0.0f);
    EXPECT_LE(a, 1.0f);
  }
}

TEST(Bsdf, KsZeroIsLambertian) {
  Material obj;
  obj.model = MaterialModel::specular_glossy;
  obj.phong_exponent = 50.0f;
  const Bsdf b = make_bsdf(obj, glm::vec3(0.7f, 0.5f, 0.3f), 0, 0);
  Rng rng(3);
  for (int i = 0; i < 1000; ++i) {
    const glm::vec3 wo = random_upper(rng), wi = random_upper(rng);
    const glm::vec3 f = eval_bsdf_cos(b, kZUp, wo, wi);
    const glm::vec3 expected = glm::vec3(0.7f, 0.5f, 0.3f) * float(wi.z / kPi);
    ASSERT_NEAR(f.x, expected.x, 1e-6f);
    ASSERT_NEAR(f.z, expected.z, 1e-6f);
    ASSERT_NEAR(pdf_bsdf(b, kZUp, wo, wi), wi.z / kPi, 1e-6f);
  }
}

// The glTF 2.0 appendix B formulas, written from the spec in double precision.
glm::dvec3 reference_f_cos(const Bsdf& b, glm::dvec3 v, glm::dvec3 l) {
  const double a = b.alpha, a2 = a * a;
  const glm::dvec3 h = glm::normalize(v + l);
  const double noh = h.z, nov = v.z, nol = l.z, voh = glm::dot(v, h);
  const double t = noh * noh * (a2 - 1.0) + 1.0;
  const double d = a2 / (kPi * t * t);
  auto lambda = [&](double c) { return 0.5 * (std::sqrt(1.0 + a2 * (1.0 - c * c) / (c * c)) - 1.0); };
  const double g2 = 1.0 / (1.0 + lambda(nov) + lambda(nol));
  const glm::dvec3 f0(b.f0);
  const glm::dvec3 fresnel = f0 + (1.0 - f0) * std::pow(1.0 - voh, 5.0);
  const glm::dvec3 f = fresnel * (d * g2 / (4.0 * nov * nol)) + (1.0 - fresnel) * glm::dvec3(b.diffuse) / kPi;
  return f * nol;
}

TEST(Bsdf, MatchesGltfSpecFormulas) {
  Rng rng(4);
  double max_rel = 0.0;
  for (int i = 0; i < 20000; ++i) {
    // f0 luminance >= 0.02: where the f90 rule leaves Schlick untouched.
    const glm::vec3 f0 = glm::vec3(0.02f) + 0.98f * glm::vec3(rng.next_float(), rng.next_float(), rng.next_float());
    const Bsdf b = make(glm::vec3(rng.next_float(), rng.next_float(), rng.next_float()), f0,
                        std::exp(std::log(0.01f) * rng.next_float()));
    const glm::vec3 wo = random_upper(rng), wi = random_upper(rng);
    if (wo.z < 1e-3f || wi.z < 1e-3f) continue;
    const glm::dvec3 ref = reference_f_cos(b, glm::dvec3(wo), glm::dvec3(wi));
    const glm::vec3 got = eval_bsdf_cos(b, kZUp, wo, wi);
    for (int c = 0; c < 3; ++c) max_rel = std::max(max_rel, std::abs(got[c] - ref[c]) / std::max(1e-12, ref[c]));
  }
  std::printf("[ measured ] max relative difference to the glTF spec formulas: %.2e\n", max_rel);
  EXPECT_LT(max_rel, 1e-4);
}

TEST(Bsdf, WhiteFurnaceLambertian) {
  for (float alpha : {kMinGgxAlpha, 0.3f, 1.0f}) {
    const Bsdf b = make(glm::vec3(1.0f), glm::vec3(0.0f), alpha);
    for (double theta : {0.0, 30.0, 60.0, 85.0, 89.9}) {
      const double a = albedo_grid(b, at_theta_deg(theta), 128, 256);
      EXPECT_NEAR(a, 1.0, 0.01) << "alpha " << alpha << " theta " << theta;
      const McEstimate mc = albedo_sampled(b, at_theta_deg(theta), 4096, 9);
      EXPECT_NEAR(mc.albedo, 1.0, 1e-5);
      EXPECT_EQ(mc.valid, 1.0);
    }
  }
}

TEST(Bsdf, PdfIntegratesToValidSampleFraction) {
  struct Case {
    float alpha;
    glm::vec3 f0, diffuse;
  };
  const Case cases[] = {{1.0f, glm::vec3(0.04f), glm::vec3(0.8f)},
                        {0.5f, glm::vec3(1.0f), glm::vec3(0.0f)},
                        {0.2f, glm::vec3(0.9f, 0.6f, 0.3f), glm::vec3(0.1f)},
                        {0.01f, glm::vec3(0.04f), glm::vec3(0.5f)},
                        {0.01f, glm::vec3(1.0f), glm::vec3(0.0f)},
                        {kMinGgxAlpha, glm::vec3(0.5f), glm::vec3(0.5f)}};
  for (const Case& c : cases) {
    const Bsdf b = make(c.diffuse, c.f0, c.alpha);
    for (double theta : {0.0, 45.0, 80.0, 89.0}) {
      const glm::vec3 wo = at_theta_deg(theta);
      const McEstimate mc = albedo_sampled(b, wo, 1u << 16, 21);
      const ProposalEstimate pe = proposal_estimate(b, wo, 1u << 17, 22);
      EXPECT_LE(pe.pdf_integral, 1.01);
      EXPECT_NEAR(pe.pdf_integral, mc.valid, 0.01) << "alpha " << c.alpha << " theta " << theta;
      if (c.alpha >= 0.2f) {
        const double grid = integrate_hemisphere(
            [&](glm::vec3 wi) { return double(pdf_bsdf(b, kZUp, wo, wi)); }, 256, 512);
        EXPECT_LE(grid, 1.001);
        EXPECT_NEAR(grid, mc.valid, 0.005) << "alpha " << c.alpha << " theta " << theta;
        std::printf("[ measured ] alpha %.3g theta %4.1f: grid integral of pdf %.5f, proposal MC %.5f, "
                    "valid sample fraction %.5f\n",
                    c.alpha, theta, grid, pe.pdf_integral, mc.valid);
      } else {
        std::printf("[ measured ] alpha %.3g theta %4.1f: proposal MC integral of pdf %.5f, valid sample "
                    "fraction %.5f\n",
                    c.alpha, theta, pe.pdf_integral, mc.valid);
      }
      // A pure specular surface seen from the normal: the VNDF is D(h) cos(theta_h) and the
      // reflection leaves the hemisphere when tan^2(theta_h) > 1, probability a^2 / (1 + a^2).
      if (theta == 0.0 && c.diffuse == glm::vec3(0.0f)) {
        const double a2 = double(c.alpha) * c.alpha;
        EXPECT_NEAR(mc.valid, 1.0 / (1.0 + a2), 2e-3);
        EXPECT_NEAR(pe.pdf_integral, 1.0 / (1.0 + a2), 0.01);
      }
    }
  }
}

TEST(Bsdf, SampleWeightAndPdfMatchEvalAndPdf) {
  Rng rng(5);
  const float alphas[] = {0.0f, kMinGgxAlpha, 0.01f, 0.1f, 0.5f, 1.0f};
  double max_weight_rel = 0.0, max_pdf_rel = 0.0;
  int valid = 0;
  for (int i = 0; i < 200000; ++i) {
    const Bsdf b = make(glm::vec3(rng.next_float() < 0.3f ? 0.0f : rng.next_float()),
                        glm::vec3(rng.next_float(), rng.next_float(), rng.next_float()), alphas[i % 6]);
    const ShadingFrame frame = make_frame(random_unit(rng), random_unit(rng));
    const glm::vec3 wo = to_world(frame, random_upper(rng));
    const BsdfSample s = sample_bsdf(b, frame, wo, {rng.next_float(), rng.next_float()}, rng.next_float());
    if (!s.valid()) continue;
    ++valid;
    const float pdf = pdf_bsdf(b, frame, wo, s.wi);
    const glm::vec3 f = eval_bsdf_cos(b, frame, wo, s.wi);
    const BsdfEval both = eval_bsdf(b, frame, wo, s.wi);
    ASSERT_EQ(both.pdf, pdf);
    ASSERT_EQ(both.f_cos, f);
    max_pdf_rel = std::max(max_pdf_rel, std::abs(double(s.pdf) - pdf) / pdf);
    for (int c = 0; c < 3; ++c) {
      const double expected = double(f[c]) / pdf;
      max_weight_rel = std::max(max_weight_rel, std::abs(s.weight[c] - expected) / std::max(expected, 1e-6));
    }
    ASSERT_NEAR(glm::length(s.wi), 1.0f, 1e-5f);
  }
  std::printf("[ measured ] %d valid samples: max rel |pdf - pdf_bsdf| %.2e, max rel |weight - eval/pdf| %.2e\n",
              valid, max_pdf_rel, max_weight_rel);
  EXPECT_GT(valid, 150000);
  EXPECT_LE(max_pdf_rel, 1e-6);
  EXPECT_LE(max_weight_rel, 1e-4);
}

TEST(Bsdf, SpecularAlbedoBoundedAndSampledCorrectly) {
  const glm::vec3 white(1.0f);
  for (float alpha : {1.0f, 0.5f, 0.2f}) {
    const Bsdf b = make(glm::vec3(0.0f), white, alpha);
    for (double theta : {0.0, 45.0, 75.0, 88.0}) {
      const glm::vec3 wo = at_theta_deg(theta);
      const double grid = albedo_grid(b, wo, 256, 512);
      const McEstimate mc = albedo_sampled(b, wo, 1u << 16, 31);
      std::printf("[ measured ] f0 1, alpha %.3g, theta %4.1f: grid albedo %.4f, sample_bsdf MC %.4f\n", alpha,
                  theta, grid, mc.albedo);
      EXPECT_LE(grid, 1.0);
      EXPECT_NEAR(mc.albedo, grid, 0.02 * grid);
    }
  }
  for (float alpha : {0.01f, kMinGgxAlpha}) {
    const Bsdf b = make(glm::vec3(0.0f), white, alpha);
    for (double theta : {0.0, 45.0, 75.0, 88.0}) {
      const glm::vec3 wo = at_theta_deg(theta);
      const McEstimate mc = albedo_sampled(b, wo, 1u << 16, 32);
      const ProposalEstimate pe = proposal_estimate(b, wo, 1u << 16, 33);
      std::printf("[ measured ] f0 1, alpha %.3g, theta %4.1f: sample_bsdf MC albedo %.4f, proposal MC %.4f\n",
                  alpha, theta, mc.albedo, pe.albedo);
      EXPECT_LE(mc.albedo, 1.0 + 1e-4);
      EXPECT_NEAR(mc.albedo, pe.albedo, 0.02 * pe.albedo);
      if (alpha == kMinGgxAlpha) {
        EXPECT_GE(mc.albedo, 0.95);
      }
    }
  }
}

TEST(Bsdf, Reciprocity) {
  Rng rng(6);
  const float alphas[] = {kMinGgxAlpha, 0.01f, 0.1f, 0.5f, 1.0f};
  double max_rel = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const Bsdf b = make(glm::vec3(rng.next_float()), glm::vec3(rng.next_float(), rng.next_float(), 0.5f), alphas[i % 5]);
    // Every tenth pair is an exact mirror configuration, down to grazing, in the z-up frame
    // (where local coordinates are exact); the others go through a random frame, whose float
    // round trip perturbs cosines by ~1e-7 absolute, so they stay above cos 1e-2.
    const bool mirror = i % 10 == 0;
    const ShadingFrame frame = mirror ? kZUp : make_frame(random_unit(rng));
    const glm::vec3 lo = random_upper(rng);
    const glm::vec3 li = mirror ? glm::vec3(-lo.x, -lo.y, lo.z) : random_upper(rng);
    const float min_cos = mirror ? 1e-4f : 1e-2f;
    if (lo.z < min_cos || li.z < min_cos) continue;
    const glm::vec3 wo = to_world(frame, lo), wi = to_world(frame, li);
    const glm::vec3 a = eval_bsdf_cos(b, frame, wo, wi) / glm::dot(wi, frame.n);
    const glm::vec3 c = eval_bsdf_cos(b, frame, wi, wo) / glm::dot(wo, frame.n);
    for (int k = 0; k < 3; ++k) max_rel = std::max(max_rel, double(std::abs(a[k] - c[k]) / std::max(a[k], 1e-12f)));
  }
  std::printf("[ measured ] reciprocity: max relative difference %.2e\n", max_rel);
  EXPECT_LT(max_rel, 1e-4);
}

// Mitsuba / pbrt style: histogram of sample_bsdf on a (cos theta, phi) grid against the
// integral of pdf_bsdf over each cell; failed samples form one more cell.
TEST(Bsdf, ChiSquareSamplesMatchPdf) {
  struct Case {
    float alpha;
    glm::vec3 f0, diffuse;
    double theta;
  };
  const Case cases[] = {{0.5f, glm::vec3(0.04f), glm::vec3(0.6f), 30.0},
                        {0.25f, glm::vec3(0.95f, 0.64f, 0.54f), glm::vec3(0.0f), 60.0},
                        {1.0f, glm::vec3(0.3f), glm::vec3(0.3f), 80.0}};
  const int n_mu = 16, n_phi = 32, sub = 12;
  const int n = 500000;
  for (const Case& c : cases) {
    const Bsdf b = make(c.diffuse, c.f0, c.alpha);
    const glm::vec3 wo = at_theta_deg(c.theta);
    std::vector<double> observed(n_mu * n_phi + 1, 0.0), expected(n_mu * n_phi + 1, 0.0);
    Rng rng(40 + int(c.theta));
    for (int i = 0; i < n; ++i) {
      const BsdfSample s = sample_bsdf(b, kZUp, wo, {rng.next_float(), rng.next_float()}, rng.next_float());
      if (!s.valid()) {
        observed.back() += 1;
        continue;
      }
      const int im = std::clamp(int(s.wi.z * n_mu), 0, n_mu - 1);
      double phi = std::atan2(double(s.wi.y), double(s.wi.x));
      if (phi < 0) phi += 2 * kPi;
      const int ip = std::clamp(int(phi / (2 * kPi) * n_phi), 0, n_phi - 1);
      observed[im * n_phi + ip] += 1;
    }
    double total = 0.0;
    for (int im = 0; im < n_mu; ++im) {
      for (int ip = 0; ip < n_phi; ++ip) {
        double sum = 0.0;
        for (int a = 0; a < sub; ++a) {
          for (int d = 0; d < sub; ++d) {
            const double mu = (im + (a + 0.5) / sub) / n_mu;
            const double phi = 2 * kPi * (ip + (d + 0.5) / sub) / n_phi;
            sum += pdf_bsdf(b, kZUp, wo, spherical(mu, phi));
          }
        }
        const double cell = sum * (1.0 / n_mu) * (2 * kPi / n_phi) / (sub * sub);
        expected[im * n_phi + ip] = n * cell;
        total += cell;
      }
    }
    expected.back() = n * std::max(0.0, 1.0 - total);
    double chi2 = 0.0, pooled_e = 0.0, pooled_o = 0.0;
    int dof = -1;
    for (size_t k = 0; k < expected.size(); ++k) {
      if (expected[k] < 5.0) {
        pooled_e += expected[k];
        pooled_o += observed[k];
        continue;
      }
      chi2 += (observed[k] - expected[k]) * (observed[k] - expected[k]) / expected[k];
      ++dof;
    }
    if (pooled_e >= 5.0) {
      chi2 += (pooled_o - pooled_e) * (pooled_o - pooled_e) / pooled_e;
      ++dof;
    } else {
      EXPECT_LT(pooled_o, 20.0) << "samples where the pdf is ~0";
    }
    const double k = dof, wa = 2.0 / (9.0 * k);
    const double critical = k * std::pow(1.0 - wa + 3.29 * std::sqrt(wa), 3.0);  // p = 5e-4
    std::printf("[ measured ] chi2 alpha %.2f theta %.0f: chi2 %.1f, dof %d, critical %.1f, failed samples %.0f "
                "(expected %.0f)\n",
                c.alpha, c.theta, chi2, dof, critical, observed.back(), expected.back());
    EXPECT_LT(chi2, critical);
  }
}

TEST(Bsdf, NoNanOrInfInDegenerateConfigurations) {
  Rng rng(7);
  const float alphas[] = {0.0f, kMinGgxAlpha, 1e-2f, 0.5f, 1.0f};
  auto finite3 = [](glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); };
  int checked = 0;
  for (int i = 0; i < 100000; ++i) {
    const Bsdf b = make(glm::vec3(rng.next_float() < 0.2f ? 0.0f : rng.next_float()),
                        rng.next_float() < 0.2f ? glm::vec3(0.0f) : glm::vec3(rng.next_float(), rng.next_float(), 1.0f),
                        alphas[i % 5]);
    const ShadingFrame frame = (i % 3 == 0) ? kZUp : make_frame(random_unit(rng));
    glm::vec3 lo;
    switch ((i / 5) % 6) {
      case 0: lo = random_unit(rng); break;                                         // either side
      case 1: lo = glm::normalize(glm::vec3(1.0f, 0.3f, 1e-7f)); break;             // grazing
      case 2: lo = glm::vec3(0, 0, 1); break;                                       // wo == n
      case 3: lo = glm::normalize(glm::vec3(rng.next_float(), 1.0f, -1e-7f)); break;  // just below
      case 4: lo = glm::vec3(1, 0, 0); break;                                       // on the horizon
      default: lo = random_upper(rng); break;
    }
    glm::vec3 li;
    switch ((i / 30) % 6) {
      case 0: li = glm::vec3(-lo.x, -lo.y, lo.z); break;  // exact mirror
      case 1: li = lo; break;
      case 2: li = -lo; break;
      case 3: li = glm::normalize(glm::vec3(-1.0f, 0.2f, 1e-7f)); break;
      case 4: li = random_unit(rng); break;
      default: li = random_upper(rng); break;
    }
    const glm::vec3 wo = to_world(frame, lo), wi = to_world(frame, li);
    const glm::vec3 f = eval_bsdf_cos(b, frame, wo, wi);
    const float pdf = pdf_bsdf(b, frame, wo, wi);
    ASSERT_TRUE(finite3(f)) << i;
    ASSERT_TRUE(std::isfinite(pdf)) << i;
    ASSERT_GE(pdf, 0.0f);
    ASSERT_GE(std::min({f.x, f.y, f.z}), 0.0f);
    // The side a direction is on is decided after the round trip through the frame; within
    // rounding of the horizon either answer is right.
    const float co = glm::dot(wo, frame.n), ci = glm::dot(wi, frame.n);
    if (co < -1e-6f || ci < -1e-6f || (frame.n == kZUp.n && (co <= 0.0f || ci <= 0.0f))) {
      ASSERT_EQ(pdf, 0.0f);
      ASSERT_EQ(f, glm::vec3(0.0f));
    }
    const glm::vec2 u = (i % 7 == 0) ? glm::vec2(0.0f) : (i % 7 == 1) ? glm::vec2(0x1.fffffep-1f)
                                                                     : glm::vec2(rng.next_float(), rng.next_float());
    const BsdfSample s = sample_bsdf(b, frame, wo, u, (i % 11 == 0) ? 0.0f : rng.next_float());
    ASSERT_TRUE(finite3(s.weight)) << i;
    ASSERT_TRUE(finite3(s.wi)) << i;
    ASSERT_TRUE(std::isfinite(s.pdf)) << i;
    ASSERT_GE(s.pdf, 0.0f);
    if (co < -1e-6f || (frame.n == kZUp.n && co <= 0.0f)) {
      ASSERT_FALSE(s.valid());
    }
    ++checked;
  }
  EXPECT_EQ(checked, 100000);
  // An exact mirror direction at the sharpest lobe: the peak is large but finite.
  const Bsdf mirror = make(glm::vec3(0.0f), glm::vec3(1.0f), kMinGgxAlpha);
  const glm::vec3 wo = glm::normalize(glm::vec3(0.6f, 0.0f, 0.8f));
  const glm::vec3 f = eval_bsdf_cos(mirror, kZUp, wo, glm::vec3(-wo.x, -wo.y, wo.z));
  const float pdf = pdf_bsdf(mirror, kZUp, wo, glm::vec3(-wo.x, -wo.y, wo.z));
  std::printf("[ measured ] alpha 1e-3 exact mirror: f*cos %.4g, pdf %.4g\n", f.x, pdf);
  EXPECT_TRUE(std::isfinite(f.x) && f.x > 1e4f);
  EXPECT_TRUE(std::isfinite(pdf) && pdf > 1e4f);
}

}  // namespace
}  // namespace fdof
