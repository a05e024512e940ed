#include "servo/interaction.h"

namespace usvs::servo {

MomentInteraction moment_interaction(const SectionIntegrals& integrals) {
  const Moments& m = integrals.moments;
  const NormalIntegrals& n = integrals.normal_integrals;
  MomentInteraction L;
  for (int i = 0; i <= 3; ++i) {
    for (int j = 0; i + j <= 3; ++j) {
      auto row = L.row(moment_index(i, j));
      row[0] = -i * m(i - 1, j);
      row[1] = -j * m(i, j - 1);
      row[2] = n.xm_minus_ym(i, j);
      row[3] = n.xm_minus_ym(i, j + 1);
      row[4] = -n.xm_minus_ym(i + 1, j);
      row[5] = i * m(i - 1, j + 1) - j * m(i + 1, j - 1);
    }
  }
  // A clipped section (section.h): the closed forms above move every segment with the tissue,
  // those on the image's border too; take back what they would have moved. With outward normal
  // nu ds = (dy, -dx): vx moves the border by -closed f nu_x ds, vy by -closed f nu_y ds, wz by
  // closed f (y nu_x - x nu_y) ds over it.
  const FixedEdgeIntegrals& e = integrals.fixed_edges;
  if (e.any) {
    for (int i = 0; i <= 3; ++i) {
      for (int j = 0; i + j <= 3; ++j) {
        auto row = L.row(moment_index(i, j));
        row[0] += e.along_y(i, j);
        row[1] -= e.along_x(i, j);
        row[5] -= e.along_y(i, j + 1) + e.along_x(i + 1, j);
      }
    }
  }
  return L;
}

Matrix6d feature_interaction(const Features& features, const SectionIntegrals& integrals) {
  return features.ds_dm * moment_interaction(integrals);
}

Matrix6d scale_rotation_columns(const Matrix6d& L, double length) {
  Matrix6d scaled = L;
  scaled.rightCols<3>() *= 1.0 / length;
  return scaled;
}

}  // namespace usvs::servo
