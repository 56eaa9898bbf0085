#include "primscene/perception/eval/metrics.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <numeric>
#include <thread>
#include <unordered_map>

#include "primscene/perception/eval/ground_truth.h"
#include "primscene/perception/eval/point_grid.h"

namespace primscene::perception {
namespace {

// The valid ground truth: finite points with a label, grouped into dense segment indices.
struct Segments {
  Eigen::Matrix3Xf points;        // valid points only
  std::vector<int> segment;       // per valid point: dense segment index
  std::vector<uint32_t> labels;   // per segment, ascending
  std::vector<int> sizes;         // |G_i|
};

Segments Group(const GroundTruthCloud& gt) {
  Segments s;
  std::map<uint32_t, int> index;
  std::vector<Eigen::Index> keep;
  const Eigen::Index n = std::min<Eigen::Index>(gt.points.cols(), static_cast<Eigen::Index>(gt.labels.size()));
  for (Eigen::Index i = 0; i < n; ++i)
    if (gt.labels[i] != 0 && gt.points.col(i).allFinite()) {
      keep.push_back(i);
      index.emplace(gt.labels[i], 0);
    }
  int k = 0;
  for (auto& [label, idx] : index) {
    idx = k++;
    s.labels.push_back(label);
  }
  s.sizes.assign(s.labels.size(), 0);
  s.points.resize(3, static_cast<Eigen::Index>(keep.size()));
  for (size_t i = 0; i < keep.size(); ++i) {
    s.points.col(static_cast<Eigen::Index>(i)) = gt.points.col(keep[i]);
    s.segment.push_back(index.at(gt.labels[keep[i]]));
    ++s.sizes[s.segment.back()];
  }
  return s;
}

// Finite inlier points of every primitive, with their owner.
struct Predicted {
  Eigen::Matrix3Xf points;
  std::vector<int> owner;
  std::vector<int64_t> sizes;  // |P_j| (finite points)
};

Predicted Gather(const std::vector<Primitive>& ps) {
  Predicted p;
  Eigen::Index total = 0;
  for (const auto& q : ps) total += q.inliers_world.cols();
  p.points.resize(3, total);
  p.sizes.assign(ps.size(), 0);
  Eigen::Index k = 0;
  for (size_t j = 0; j < ps.size(); ++j)
    for (Eigen::Index i = 0; i < ps[j].inliers_world.cols(); ++i) {
      if (!ps[j].inliers_world.col(i).allFinite()) continue;
      p.points.col(k++) = ps[j].inliers_world.col(i);
      p.owner.push_back(static_cast<int>(j));
      ++p.sizes[j];
    }
  p.points.conservativeResize(3, k);
  return p;
}

MetricsResult Finish(const Segments& s, std::vector<SegmentScore> scores) {
  MetricsResult r;
  r.segments = static_cast<int>(s.labels.size());
  double a = 0, b = 0;
  for (const auto& sc : scores) {
    a += sc.inlier;
    b += sc.overlap;
  }
  if (r.segments > 0) {
    r.inlier_index = a / r.segments;
    r.overlapping_index = b / r.segments;
  }
  r.per_segment = std::move(scores);
  return r;
}

std::vector<SegmentScore> Blank(const Segments& s) {
  std::vector<SegmentScore> out(s.labels.size());
  for (size_t i = 0; i < out.size(); ++i) {
    out[i].label = s.labels[i];
    out[i].points = s.sizes[i];
  }
  return out;
}

void OfferInlier(SegmentScore* sc, int j, int64_t count) {
  const double ratio = static_cast<double>(count) / static_cast<double>(sc->points);
  if (ratio > sc->inlier) {
    sc->inlier = ratio;
    sc->inlier_primitive = j;
  }
}

// Eq. (11)'s two counts for one (segment, primitive) pair: |M(G_i, P_j)| and |M(P_j, G_i)|.
struct Overlap {
  int64_t covered = 0, claimed = 0;
};

void OfferOverlap(SegmentScore* sc, int j, const Overlap& o, int64_t uni) {
  const int64_t inter = o.covered + o.claimed;
  const double iou = static_cast<double>(inter) / static_cast<double>(uni);
  if (iou > sc->overlap) {
    sc->overlap = iou;
    sc->overlap_primitive = j;
    sc->overlap_intersection = inter;
    sc->overlap_union = uni;
    sc->overlap_covered = o.covered;
  }
}

double Cell(const MetricsConfig& c) { return c.grid_cell_m > 0 ? c.grid_cell_m : std::max(c.eps_m, 0.01); }

}  // namespace

std::vector<std::string> Validate(const MetricsConfig& c) {
  std::vector<std::string> e;
  if (!(c.eps_m >= 0)) e.push_back("eval.eps_m must be >= 0");
  if (!(c.grid_cell_m >= 0)) e.push_back("eval.grid_cell_m must be >= 0");
  return e;
}

namespace {
template <typename Point>
GroundTruthCloud ToGroundTruthOf(const pcl::PointCloud<Point>& cloud) {
  GroundTruthCloud gt;
  gt.points.resize(3, static_cast<Eigen::Index>(cloud.size()));
  Eigen::Index k = 0;
  for (const auto& p : cloud.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    gt.points.col(k++) = Eigen::Vector3f(p.x, p.y, p.z);
    gt.labels.push_back(p.label);
  }
  gt.points.conservativeResize(3, k);
  return gt;
}
}  // namespace

GroundTruthCloud ToGroundTruth(const LabelledCloud& cloud) { return ToGroundTruthOf(cloud); }
GroundTruthCloud ToGroundTruth(const pcl::PointCloud<pcl::PointXYZL>& cloud) { return ToGroundTruthOf(cloud); }

OverlapShortfall SplitOverlapShortfall(const MetricsResult& r, int small_points, double min_share) {
  OverlapShortfall out;
  if (r.segments <= 0) return out;
  for (const auto& sc : r.per_segment) {
    OverlapShortfall::Part& part = sc.points < small_points         ? out.small
                                   : sc.OverlapCoverage() < min_share ? out.under_covered
                                   : sc.OverlapPurity() < min_share   ? out.over_merged
                                                                      : out.rest;
    ++part.segments;
    part.loss += (1 - sc.overlap) / r.segments;
  }
  return out;
}

std::string DescribeOverlapShortfall(const MetricsResult& r) {
  const OverlapShortfall s = SplitOverlapShortfall(r);
  const int share = static_cast<int>(std::lround(100 * kMinOverlapShare));
  char line[320];
  std::snprintf(line, sizeof line,
                "OverlappingIndex shortfall %.3f by segment: under %d points %.3f (%d), covered < %d %% by its best "
                "primitive %.3f (%d), that primitive < %d %% on it %.3f (%d), the rest %.3f (%d)",
                r.segments > 0 ? 1 - r.overlapping_index : 0.0, kSmallSegmentPoints, s.small.loss, s.small.segments,
                share, s.under_covered.loss, s.under_covered.segments, share, s.over_merged.loss,
                s.over_merged.segments, s.rest.loss, s.rest.segments);
  return line;
}

MetricsResult ComputeMetrics(const GroundTruthCloud& gt, const std::vector<Primitive>& ps, const MetricsConfig& cfg) {
  const Segments s = Group(gt);
  std::vector<SegmentScore> scores = Blank(s);
  const int m = static_cast<int>(s.labels.size()), n = static_cast<int>(ps.size());
  if (m == 0) return Finish(s, std::move(scores));
  const double eps = cfg.eps_m;
  const PointGrid gt_grid(s.points, Cell(cfg));

  // Eqs. (5), (7), (8): ground-truth points inside each eps-extended box.
  std::vector<int64_t> count(m, 0);
  std::vector<int> touched;
  for (int j = 0; j < n; ++j) {
    const Obb& b = ps[j].obb;
    const Eigen::Vector3d r = b.rotation.cwiseAbs() * (b.half_extents_m.array() + eps).matrix();
    gt_grid.ForEachInBox(Eigen::AlignedBox3d(b.centre - r, b.centre + r), [&](int i) {
      if (!b.Contains(s.points.col(i).cast<double>(), eps)) return;
      if (count[s.segment[i]]++ == 0) touched.push_back(s.segment[i]);
    });
    for (int seg : touched) {
      OfferInlier(&scores[seg], j, count[seg]);
      count[seg] = 0;
    }
    touched.clear();
  }

  // Eqs. (9)-(11): M(G_i, P_j) and M(P_j, G_i) counted per (i, j) pair that has any neighbour.
  const Predicted p = Gather(ps);
  const PointGrid pred_grid(p.points, Cell(cfg));
  std::unordered_map<uint64_t, Overlap> inter;  // key i * n + j
  std::vector<int> stamp_j(n, -1), stamp_i(m, -1);
  for (Eigen::Index g = 0; g < s.points.cols(); ++g) {
    const int seg = s.segment[g];
    pred_grid.ForEachWithin(s.points.col(g).cast<double>(), eps, [&](int k) {
      const int j = p.owner[k];
      if (stamp_j[j] == g) return;
      stamp_j[j] = static_cast<int>(g);
      ++inter[static_cast<uint64_t>(seg) * n + j].covered;
    });
  }
  for (Eigen::Index k = 0; k < p.points.cols(); ++k) {
    const int j = p.owner[k];
    gt_grid.ForEachWithin(p.points.col(k).cast<double>(), eps, [&](int g) {
      const int seg = s.segment[g];
      if (stamp_i[seg] == k) return;
      stamp_i[seg] = static_cast<int>(k);
      ++inter[static_cast<uint64_t>(seg) * n + j].claimed;
    });
  }
  std::vector<std::vector<std::pair<int, Overlap>>> per_seg(m);
  for (const auto& [key, c] : inter) per_seg[key / n].emplace_back(static_cast<int>(key % n), c);
  for (int seg = 0; seg < m; ++seg) {
    std::sort(per_seg[seg].begin(), per_seg[seg].end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& [j, c] : per_seg[seg]) OfferOverlap(&scores[seg], j, c, s.sizes[seg] + p.sizes[j]);
  }
  return Finish(s, std::move(scores));
}

MetricsResult ComputeMetricsBruteForce(const GroundTruthCloud& gt, const std::vector<Primitive>& ps,
                                       const MetricsConfig& cfg) {
  const Segments s = Group(gt);
  std::vector<SegmentScore> scores = Blank(s);
  const int m = static_cast<int>(s.labels.size()), n = static_cast<int>(ps.size());
  const double eps2 = cfg.eps_m * cfg.eps_m;
  const Predicted p = Gather(ps);
  for (int j = 0; j < n; ++j) {
    std::vector<int64_t> count(m, 0);
    for (Eigen::Index g = 0; g < s.points.cols(); ++g)
      if (ps[j].obb.Contains(s.points.col(g).cast<double>(), cfg.eps_m)) ++count[s.segment[g]];
    for (int seg = 0; seg < m; ++seg)
      if (count[seg] > 0) OfferInlier(&scores[seg], j, count[seg]);
  }
  for (int seg = 0; seg < m; ++seg)
    for (int j = 0; j < n; ++j) {
      int64_t mg = 0, mp = 0;
      for (Eigen::Index g = 0; g < s.points.cols(); ++g) {
        if (s.segment[g] != seg) continue;
        for (Eigen::Index k = 0; k < p.points.cols(); ++k)
          if (p.owner[k] == j && SquaredDistance(s.points, g, p.points, k) <= eps2) {
            ++mg;
            break;
          }
      }
      for (Eigen::Index k = 0; k < p.points.cols(); ++k) {
        if (p.owner[k] != j) continue;
        for (Eigen::Index g = 0; g < s.points.cols(); ++g)
          if (s.segment[g] == seg && SquaredDistance(s.points, g, p.points, k) <= eps2) {
            ++mp;
            break;
          }
      }
      if (mg + mp > 0) OfferOverlap(&scores[seg], j, Overlap{mg, mp}, s.sizes[seg] + p.sizes[j]);
    }
  return Finish(s, std::move(scores));
}

// --- incremental ----------------------------------------------------------------------------------
namespace {

// Per-segment counts one primitive contributes (only non-zero entries, ascending segment).
struct Contribution {
  uint64_t hash = 0;
  int64_t size = 0;                                  // |P_j|, finite inliers
  std::vector<std::pair<int, int64_t>> inlier;       // eq. (7): GT points of the segment in the eps-OBB
  std::vector<std::pair<int, Overlap>> overlap;      // eq. (11): |M(G_i, P_j)| and |M(P_j, G_i)|
};

// FNV-1a-style over 8-byte words, with a shift to fold the high bits down (then the tail bytes):
// it only has to notice a changed primitive, and every stored primitive's inliers are hashed on
// every view, so words, not bytes.
uint64_t Fnv(uint64_t h, const void* data, size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    uint64_t w;
    std::memcpy(&w, b + i, 8);
    h = (h ^ w) * 1099511628211ull;
    h ^= h >> 29;
  }
  for (; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  return h;
}

uint64_t ContentHash(const Primitive& p) {
  uint64_t h = 1469598103934665603ull;
  h = Fnv(h, p.inliers_world.data(), sizeof(float) * p.inliers_world.size());
  h = Fnv(h, p.obb.centre.data(), sizeof(double) * 3);
  h = Fnv(h, p.obb.rotation.data(), sizeof(double) * 9);
  h = Fnv(h, p.obb.half_extents_m.data(), sizeof(double) * 3);
  return h;
}

// The touched entries of `dense` in ascending segment order; they are reset for the next use.
template <typename T>
std::vector<std::pair<int, T>> Sparse(std::vector<T>* dense, std::vector<int>* touched) {
  std::sort(touched->begin(), touched->end());
  std::vector<std::pair<int, T>> out;
  for (int seg : *touched) {
    out.emplace_back(seg, (*dense)[seg]);
    (*dense)[seg] = T{};
  }
  touched->clear();
  return out;
}

}  // namespace

struct MetricsTracker::Impl {
  MetricsConfig cfg;
  Segments s;
  std::unique_ptr<PointGrid> gt_grid;  // with the segments as groups
  std::map<int, Contribution> cache;  // by primitive id
  // Per-thread working buffers of Compute(), reset after each use.
  struct Scratch {
    std::vector<int64_t> dense;
    std::vector<Overlap> dense_overlap;
    std::vector<int> touched;
    std::vector<int> stamp;  // per segment, for M(P_j, G_i)
  };

  // The scores of one memory state from its primitives' contributions, in memory order.
  MetricsResult Assemble(const std::vector<const Contribution*>& cs) const;

  // One primitive's contribution; reads only the ground truth, so threads may share it.
  Contribution Compute(const Primitive& prim, Scratch* w) const {
    Contribution c;
    const double eps = cfg.eps_m;
    const int m = static_cast<int>(s.labels.size());
    std::vector<int64_t>& dense = w->dense;
    std::vector<Overlap>& dense_overlap = w->dense_overlap;
    std::vector<int>& touched = w->touched;
    std::vector<int>& stamp = w->stamp;
    dense.assign(m, 0);
    // Eq. (7): GT points inside the eps-extended OBB.
    const Obb& b = prim.obb;
    const Eigen::Vector3d r = b.rotation.cwiseAbs() * (b.half_extents_m.array() + eps).matrix();
    gt_grid->ForEachInBox(Eigen::AlignedBox3d(b.centre - r, b.centre + r), [&](int i) {
      if (!b.Contains(s.points.col(i).cast<double>(), eps)) return;
      if (dense[s.segment[i]]++ == 0) touched.push_back(s.segment[i]);
    });
    c.inlier = Sparse(&dense, &touched);
    // Eq. (11) for this primitive: finite inliers, their grid, then both directions.
    Eigen::Matrix3Xf pts(3, prim.inliers_world.cols());
    Eigen::Index k = 0;
    Eigen::AlignedBox3d bounds;
    for (Eigen::Index i = 0; i < prim.inliers_world.cols(); ++i)
      if (prim.inliers_world.col(i).allFinite()) {
        pts.col(k++) = prim.inliers_world.col(i);
        bounds.extend(prim.inliers_world.col(i).cast<double>());
      }
    pts.conservativeResize(3, k);
    c.size = k;
    if (k == 0) return c;
    const PointGrid pred_grid(pts, Cell(cfg));
    // |M(G_i, P_j)|: GT points with a point of P_j within eps.
    const Eigen::AlignedBox3d reach(bounds.min().array() - eps, bounds.max().array() + eps);
    dense_overlap.resize(m);
    auto count = [&](int seg) -> Overlap& {
      Overlap& o = dense_overlap[seg];
      if (o.covered == 0 && o.claimed == 0) touched.push_back(seg);
      return o;
    };
    gt_grid->ForEachInBoxNear(reach, pred_grid, eps, [&](int g) { ++count(s.segment[g]).covered; });
    // |M(P_j, G_i)|: points of P_j with a GT point of G_i within eps.
    stamp.assign(m, -1);
    gt_grid->ForEachGroupWithinOf(
        pred_grid, eps, [&](int q, int seg) { return stamp[seg] == q; },
        [&](int q, int seg) {
          stamp[seg] = q;
          ++count(seg).claimed;
        });
    c.overlap = Sparse(&dense_overlap, &touched);
    return c;
  }
};

MetricsTracker::MetricsTracker(const GroundTruthCloud& gt, const MetricsConfig& config, int threads)
    : impl_(std::make_unique<Impl>()), threads_(std::max(1, threads)) {
  impl_->cfg = config;
  impl_->s = Group(gt);
  impl_->gt_grid = std::make_unique<PointGrid>(impl_->s.points, Cell(config), &impl_->s.segment);
}

MetricsTracker::~MetricsTracker() = default;

MetricsResult MetricsTracker::Impl::Assemble(const std::vector<const Contribution*>& cs) const {
  std::vector<SegmentScore> scores = Blank(s);
  // Offer in primitive order, as ComputeMetrics does, so ties resolve identically.
  for (size_t j = 0; j < cs.size(); ++j)
    for (const auto& [seg, count] : cs[j]->inlier) OfferInlier(&scores[seg], static_cast<int>(j), count);
  for (size_t j = 0; j < cs.size(); ++j)
    for (const auto& [seg, count] : cs[j]->overlap)
      OfferOverlap(&scores[seg], static_cast<int>(j), count, s.sizes[seg] + cs[j]->size);
  return Finish(s, std::move(scores));
}

MetricsResult MetricsTracker::Score(const std::vector<Primitive>& ps) {
  Impl& I = *impl_;
  recomputed_last_ = 0;
  // A primitive without an id is keyed by its position and never reused.
  auto key = [&ps](size_t j) { return ps[j].id >= 0 ? ps[j].id : -1 - static_cast<int>(j); };
  std::map<int, Contribution> next;
  Impl::Scratch scratch;
  for (size_t j = 0; j < ps.size(); ++j) {
    const uint64_t h = ContentHash(ps[j]);
    auto it = I.cache.find(ps[j].id);
    if (it != I.cache.end() && it->second.hash == h && ps[j].id >= 0) {
      next[ps[j].id] = std::move(it->second);
    } else {
      Contribution c = I.Compute(ps[j], &scratch);
      c.hash = h;
      ++recomputed_last_;
      next[key(j)] = std::move(c);
    }
  }
  I.cache = std::move(next);
  std::vector<const Contribution*> contributions;
  for (size_t j = 0; j < ps.size(); ++j) contributions.push_back(&I.cache.at(key(j)));
  return I.Assemble(contributions);
}

std::vector<MetricsResult> MetricsTracker::ScoreAll(const ModelHistory& h, std::vector<double>* view_ms) {
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  Impl& I = *impl_;
  const size_t nv = h.versions();
  std::vector<Contribution> computed(nv);
  std::vector<double> compute_ms(nv, 0);
  std::vector<size_t> todo(nv);
  std::iota(todo.begin(), todo.end(), size_t{0});
  // Largest first, taken from a shared counter: the threads finish together. The contributions
  // do not depend on which thread computes them.
  std::stable_sort(todo.begin(), todo.end(), [&h](size_t a, size_t b) {
    return h.version(a).inliers_world.cols() > h.version(b).inliers_world.cols();
  });
  std::atomic<size_t> next{0};
  auto work = [&] {
    Impl::Scratch scratch;
    for (size_t q; (q = next.fetch_add(1)) < todo.size();) {
      const size_t k = todo[q];
      const auto t0 = Clock::now();
      computed[k] = I.Compute(h.version(k), &scratch);
      computed[k].hash = h.version_hash(k);
      compute_ms[k] = ms(t0, Clock::now());
    }
  };
  const int workers = static_cast<int>(std::min<size_t>(static_cast<size_t>(threads_), std::max<size_t>(1, todo.size())));
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();

  std::vector<MetricsResult> results;
  if (view_ms) view_ms->assign(h.size(), 0);
  std::vector<char> shown(nv, 0);
  for (size_t t = 0; t < h.size(); ++t) {
    const auto t0 = Clock::now();
    std::vector<const Contribution*> cs;
    double first_ms = 0;
    int recomputed = 0;
    for (size_t k : h.view(t)) {
      cs.push_back(&computed[k]);
      if (!shown[k]) {
        shown[k] = 1;
        first_ms += compute_ms[k];
        ++recomputed;
      }
    }
    results.push_back(I.Assemble(cs));
    recomputed_last_ = recomputed;
    if (view_ms) (*view_ms)[t] = first_ms + ms(t0, Clock::now());
  }
  // Continue from the last view, as a sequence of Score() calls would.
  if (h.size() > 0) {
    std::map<int, Contribution> cache;
    const auto& last = h.view(h.size() - 1);
    for (size_t j = 0; j < last.size(); ++j) {
      const Primitive& p = h.version(last[j]);
      cache[p.id >= 0 ? p.id : -1 - static_cast<int>(j)] = std::move(computed[last[j]]);
    }
    I.cache = std::move(cache);
  }
  return results;
}

// --- history --------------------------------------------------------------------------------------
void ModelHistory::Add(std::vector<Primitive> state) {
  std::vector<size_t> view;
  view.reserve(state.size());
  for (auto& p : state) {
    const uint64_t h = ContentHash(p);
    if (p.id >= 0) {
      auto it = latest_.find(p.id);
      if (it != latest_.end() && versions_[it->second].hash == h) {
        view.push_back(it->second);
        continue;
      }
      latest_[p.id] = versions_.size();
    }
    view.push_back(versions_.size());
    versions_.push_back({std::move(p), h});
  }
  views_.push_back(std::move(view));
}

void ModelHistory::Clear() {
  versions_.clear();
  views_.clear();
  latest_.clear();
}

}  // namespace primscene::perception
