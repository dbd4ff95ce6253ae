#include "metrobot/core/triangle_bvh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace metrobot {

namespace triangle_bvh_detail {

struct Box {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void grow(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void grow(const Box& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  double area() const {
    if (!(hi.x() >= lo.x())) return 0;
    const Vec3 d = hi - lo;
    return 2 * (d.x() * d.y() + d.y() * d.z() + d.z() * d.x());
  }
};

// Slab test; returns the entry distance or +inf when the box is missed within (t0, t1).
double ray_box(const Vec3& lo, const Vec3& hi, const Vec3& o, const Vec3& inv, double t0, double t1) {
  for (int a = 0; a < 3; ++a) {
    double ta = (lo[a] - o[a]) * inv[a], tb = (hi[a] - o[a]) * inv[a];
    if (ta > tb) std::swap(ta, tb);
    // NaN (0 * inf when the origin lies on a slab plane) must not reject: keep the old bound.
    if (ta > t0) t0 = ta;
    if (tb < t1) t1 = tb;
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}

double box_distance2(const Vec3& lo, const Vec3& hi, const Vec3& p) {
  const Vec3 d = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
  return d.squaredNorm();
}

// Moller-Trumbore; returns t or +inf, with barycentrics. `scale` = |b-a| |c-a| |d|:
// rays (nearly) parallel to the plane, relative to it, miss.
double ray_triangle(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c, double scale, double& u,
                    double& v) {
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 pv = d.cross(e2);
  const double det = e1.dot(pv);
  if (!(std::abs(det) > 1e-14 * scale)) return std::numeric_limits<double>::infinity();
  const double inv = 1.0 / det;
  const Vec3 tv = o - a;
  u = tv.dot(pv) * inv;
  if (u < 0 || u > 1) return std::numeric_limits<double>::infinity();
  const Vec3 qv = tv.cross(e1);
  v = d.dot(qv) * inv;
  if (v < 0 || u + v > 1) return std::numeric_limits<double>::infinity();
  return e2.dot(qv) * inv;
}

/// Traversal stack: on the C++ stack for ordinary trees, on the heap for
/// pathologically deep ones (a DFS that pushes both children needs depth + 1).
template <class T, int N>
struct Stack {
  T local[N];
  std::vector<T> heap;
  T* data;
  int capacity;
  explicit Stack(int depth) : data(local), capacity(N) {
    if (depth + 2 > N) {
      heap.resize(static_cast<size_t>(depth) + 2);
      data = heap.data();
      capacity = static_cast<int>(heap.size());
    }
  }
};

}  // namespace triangle_bvh_detail

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return a;  // degenerate triangle
  const double v = vb / denom, w = vc / denom;
  return a + ab * v + ac * w;
}

TriangleBvh::TriangleBvh(const std::vector<Vec3>& V, const std::vector<Triangle>& F) {
  using triangle_bvh_detail::Box;
  const int n = static_cast<int>(F.size());
  const int nv = static_cast<int>(V.size());
  for (const auto& t : F)
    for (int k = 0; k < 3; ++k) MB_DEMAND(t[k] >= 0 && t[k] < nv, "triangle index out of range");
  if (n == 0) return;
  std::vector<int> prims(n);
  std::vector<Box> tri_box(n);
  std::vector<Vec3> centroid(n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) tri_box[i].grow(V[F[i][k]]);
    centroid[i] = 0.5 * (tri_box[i].lo + tri_box[i].hi);
    prims[i] = i;
  }
  nodes_.reserve(2 * static_cast<size_t>(n / kLeafSize + 1));
  nodes_.push_back({});
  struct Task {
    int node, first, count, depth;
  };
  std::vector<Task> stack{{0, 0, n, 1}};
  while (!stack.empty()) {
    const Task task = stack.back();
    stack.pop_back();
    depth_ = std::max(depth_, task.depth);
    Box bounds, cbounds;
    for (int i = task.first; i < task.first + task.count; ++i) {
      bounds.grow(tri_box[prims[i]]);
      cbounds.grow(centroid[prims[i]]);
    }
    nodes_[task.node].lo = bounds.lo;
    nodes_[task.node].hi = bounds.hi;
    auto make_leaf = [&]() {
      nodes_[task.node].left_or_first = task.first;
      nodes_[task.node].count = task.count;
    };
    auto split = [&](int nl) {
      const int left = static_cast<int>(nodes_.size());
      nodes_.push_back({});
      nodes_.push_back({});
      nodes_[task.node].left_or_first = left;
      nodes_[task.node].count = 0;
      stack.push_back({left, task.first, nl, task.depth + 1});
      stack.push_back({left + 1, task.first + nl, task.count - nl, task.depth + 1});
    };
    if (task.count <= kLeafSize) {
      make_leaf();
      continue;
    }
    // Binned SAH over the axis of largest centroid extent.
    const Vec3 ext = cbounds.hi - cbounds.lo;
    int axis = 0;
    if (ext.y() > ext[axis]) axis = 1;
    if (ext.z() > ext[axis]) axis = 2;
    if (!(ext[axis] > 0)) {  // all centroids coincide: split in the middle of the list
      split(task.count / 2);
      continue;
    }
    std::array<Box, kBins> bin_box;
    std::array<int, kBins> bin_count{};
    const double k = kBins / ext[axis];
    auto bin_of = [&](int prim) {
      return std::min(kBins - 1, static_cast<int>((centroid[prim][axis] - cbounds.lo[axis]) * k));
    };
    for (int i = task.first; i < task.first + task.count; ++i) {
      const int b = bin_of(prims[i]);
      bin_count[b]++;
      bin_box[b].grow(tri_box[prims[i]]);
    }
    std::array<double, kBins - 1> left_cost{}, right_area{};
    std::array<int, kBins - 1> right_n{};
    {
      Box acc;
      int cnt = 0;
      for (int b = kBins - 1; b > 0; --b) {
        acc.grow(bin_box[b]);
        cnt += bin_count[b];
        right_area[b - 1] = acc.area();
        right_n[b - 1] = cnt;
      }
      acc = Box();
      cnt = 0;
      for (int b = 0; b < kBins - 1; ++b) {
        acc.grow(bin_box[b]);
        cnt += bin_count[b];
        left_cost[b] = acc.area() * cnt;
      }
    }
    int best = -1;
    double best_cost = std::numeric_limits<double>::infinity();
    for (int b = 0; b < kBins - 1; ++b) {
      if (right_n[b] == 0 || right_n[b] == task.count) continue;
      const double c = left_cost[b] + right_area[b] * right_n[b];
      if (c < best_cost) {
        best_cost = c;
        best = b;
      }
    }
    int mid;
    if (best < 0) {
      mid = task.first + task.count / 2;
      std::nth_element(prims.begin() + task.first, prims.begin() + mid, prims.begin() + task.first + task.count,
                       [&](int a, int b) { return centroid[a][axis] < centroid[b][axis]; });
    } else {
      auto it = std::partition(prims.begin() + task.first, prims.begin() + task.first + task.count,
                               [&](int p) { return bin_of(p) <= best; });
      mid = static_cast<int>(it - prims.begin());
    }
    const int nl = mid - task.first;
    if (nl == 0 || nl == task.count) {
      make_leaf();
      continue;
    }
    split(nl);
  }
  tris_.resize(n);
  normal_.resize(n);
  area_.resize(n);
  for (int i = 0; i < n; ++i) {
    const int j = prims[i];
    const auto& f = F[j];
    Tri& t = tris_[i];
    t.a = V[f[0]];
    t.b = V[f[1]];
    t.c = V[f[2]];
    const Vec3 e1 = t.b - t.a, e2 = t.c - t.a;
    t.edge_scale = e1.norm() * e2.norm();
    t.index = j;
    const Vec3 nn = e1.cross(e2);
    const double l = nn.norm();
    normal_[j] = l > 0 ? Vec3(nn / l) : Vec3::Zero();
    area_[j] = 0.5 * l;
  }
}

TriangleBvh::RayHit TriangleBvh::intersect(const Vec3& o, const Vec3& d, double t_min, double t_max) const {
  using namespace triangle_bvh_detail;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  RayHit best;
  if (nodes_.empty()) return best;
  const Vec3 inv(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
  const double dn = d.norm();
  double tbest = t_max;
  if (ray_box(nodes_[0].lo, nodes_[0].hi, o, inv, t_min, tbest) == kInf) return best;
  Stack<int, kLocalStack> st(depth_);
  int* stack = st.data;
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& nd = nodes_[stack[--sp]];
    if (nd.count > 0) {
      for (int i = nd.left_or_first; i < nd.left_or_first + nd.count; ++i) {
        const Tri& tri = tris_[i];
        double u = 0, v = 0;
        const double th = ray_triangle(o, d, tri.a, tri.b, tri.c, tri.edge_scale * dn, u, v);
        if (th > t_min && th < tbest) {
          tbest = th;
          best.hit = true;
          best.t = th;
          best.triangle = tri.index;
          best.u = u;
          best.v = v;
        }
      }
      continue;
    }
    const int l = nd.left_or_first, r = l + 1;
    const double tl = ray_box(nodes_[l].lo, nodes_[l].hi, o, inv, t_min, tbest);
    const double tr = ray_box(nodes_[r].lo, nodes_[r].hi, o, inv, t_min, tbest);
    const bool hl = tl != kInf, hr = tr != kInf;
    MB_DEMAND(sp + 2 <= st.capacity, "BVH traversal stack overflow");
    if (hl && hr) {  // push the farther first so the nearer is visited first
      if (tl < tr) {
        stack[sp++] = r;
        stack[sp++] = l;
      } else {
        stack[sp++] = l;
        stack[sp++] = r;
      }
    } else if (hl) {
      stack[sp++] = l;
    } else if (hr) {
      stack[sp++] = r;
    }
  }
  return best;
}

bool TriangleBvh::occluded(const Vec3& o, const Vec3& d, double t_min, double t_max) const {
  using namespace triangle_bvh_detail;
  if (nodes_.empty()) return false;
  const Vec3 inv(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
  const double dn = d.norm();
  Stack<int, kLocalStack> st(depth_);
  int* stack = st.data;
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& nd = nodes_[stack[--sp]];
    if (ray_box(nd.lo, nd.hi, o, inv, t_min, t_max) == std::numeric_limits<double>::infinity()) continue;
    if (nd.count > 0) {
      for (int i = nd.left_or_first; i < nd.left_or_first + nd.count; ++i) {
        const Tri& tri = tris_[i];
        double u = 0, v = 0;
        const double th = ray_triangle(o, d, tri.a, tri.b, tri.c, tri.edge_scale * dn, u, v);
        if (th > t_min && th < t_max) return true;
      }
      continue;
    }
    MB_DEMAND(sp + 2 <= st.capacity, "BVH traversal stack overflow");
    stack[sp++] = nd.left_or_first;
    stack[sp++] = nd.left_or_first + 1;
  }
  return false;
}

TriangleBvh::ClosestPoint TriangleBvh::closest_point(const Vec3& p, double max_distance_m) const {
  using namespace triangle_bvh_detail;
  ClosestPoint best;
  if (nodes_.empty()) return best;
  double best2 =
      max_distance_m == std::numeric_limits<double>::infinity() ? max_distance_m : max_distance_m * max_distance_m;
  struct Item {
    int node;
    double d2;
  };
  Stack<Item, kLocalStack> st(depth_);
  Item* stack = st.data;
  int sp = 0;
  stack[sp++] = {0, box_distance2(nodes_[0].lo, nodes_[0].hi, p)};
  while (sp > 0) {
    const Item it = stack[--sp];
    if (it.d2 > best2) continue;
    const Node& nd = nodes_[it.node];
    if (nd.count > 0) {
      for (int i = nd.left_or_first; i < nd.left_or_first + nd.count; ++i) {
        const Tri& tri = tris_[i];
        const Vec3 q = closest_point_on_triangle(p, tri.a, tri.b, tri.c);
        const double d2 = (q - p).squaredNorm();
        if (d2 < best2 || (best.triangle < 0 && d2 <= best2)) {
          best2 = d2;
          best.point = q;
          best.triangle = tri.index;
        }
      }
      continue;
    }
    const int l = nd.left_or_first, r = l + 1;
    const double dl = box_distance2(nodes_[l].lo, nodes_[l].hi, p), dr = box_distance2(nodes_[r].lo, nodes_[r].hi, p);
    MB_DEMAND(sp + 2 <= st.capacity, "BVH closest-point stack overflow");
    if (dl < dr) {
      if (dr <= best2) stack[sp++] = {r, dr};
      if (dl <= best2) stack[sp++] = {l, dl};
    } else {
      if (dl <= best2) stack[sp++] = {l, dl};
      if (dr <= best2) stack[sp++] = {r, dr};
    }
  }
  if (best.triangle >= 0) best.distance_m = std::sqrt(best2);
  return best;
}

}  // namespace metrobot
