#include "meshgen/delaunay.hpp"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <stdexcept>
#include <utility>

namespace qusi::meshgen {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Fb = CGAL::Triangulation_face_base_with_info_2<int, K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Dt = CGAL::Delaunay_triangulation_2<K, Tds>;
}  // namespace

Triangulation delaunay(std::span<const geom::Vec2> points) {
  std::vector<std::pair<K::Point_2, int>> in;
  in.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    in.emplace_back(K::Point_2(points[i].x(), points[i].y()), static_cast<int>(i));
  }
  Dt dt;
  dt.insert(in.begin(), in.end());  // spatially sorted insertion
  if (dt.number_of_vertices() != points.size()) {
    throw std::invalid_argument("delaunay: duplicate points");
  }
  Triangulation out;
  out.tri.reserve(2 * points.size());
  int n = 0;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) f->info() = n++;
  for (auto f = dt.all_faces_begin(); f != dt.all_faces_end(); ++f) {
    if (dt.is_infinite(f)) f->info() = -1;
  }
  out.tri.resize(n);
  out.nbr.resize(n);
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f) {
    const int t = f->info();
    for (int k = 0; k < 3; ++k) {
      out.tri[t][k] = f->vertex(k)->info();
      out.nbr[t][k] = f->neighbor(k)->info();
    }
  }
  return out;
}

}  // namespace qusi::meshgen
