// Writes an FRF to .mat and reads it back with libmatio's reader (independent of the writer's path).
#include <matio.h>

#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "rt/ident/export/mat_export.hpp"

TEST(MatExport, RoundTripThroughLibmatio) {
  std::vector<rt::ident::FrfPoint> frf(3);
  std::vector<rt::ident::Matrix4cd> model(3);
  for (int k = 0; k < 3; ++k) {
    frf[k].frequency_hz = 10.0 * (k + 1);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        frf[k].plant(i, j) = {1e-6 * (i + 1) + 1e-7 * j, -1e-6 * k};
        frf[k].coherence(i, j) = 0.9 + 0.01 * i;
        model[k](i, j) = {2.0 * i, 3.0 * j + k};
      }
  }
  const std::string path = (std::filesystem::temp_directory_path() / "ident_frf_test.mat").string();
  rt::ident::write_frf_mat(path, frf, model);
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(mat, nullptr);
  matvar_t* f = Mat_VarRead(mat, "frequency_hz");
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->dims[0], 3u);
  EXPECT_DOUBLE_EQ(static_cast<double*>(f->data)[2], 30.0);
  Mat_VarFree(f);
  matvar_t* g = Mat_VarRead(mat, "G");
  ASSERT_NE(g, nullptr);
  ASSERT_EQ(g->rank, 3);
  EXPECT_TRUE(g->isComplex);
  const auto* z = static_cast<mat_complex_split_t*>(g->data);
  // G(3, 2, 2) in MATLAB = plant(2, 1) of point 1
  const std::size_t idx = 2 + 4 * 1 + 16 * 1;
  EXPECT_DOUBLE_EQ(static_cast<double*>(z->Re)[idx], frf[1].plant(2, 1).real());
  EXPECT_DOUBLE_EQ(static_cast<double*>(z->Im)[idx], frf[1].plant(2, 1).imag());
  Mat_VarFree(g);
  matvar_t* gm = Mat_VarRead(mat, "G_model");
  ASSERT_NE(gm, nullptr);
  EXPECT_DOUBLE_EQ(static_cast<double*>(static_cast<mat_complex_split_t*>(gm->data)->Im)[idx], model[1](2, 1).imag());
  Mat_VarFree(gm);
  matvar_t* c = Mat_VarRead(mat, "coherence");
  ASSERT_NE(c, nullptr);
  EXPECT_DOUBLE_EQ(static_cast<double*>(c->data)[3], 0.93);
  Mat_VarFree(c);
  Mat_Close(mat);
  std::filesystem::remove(path);
  EXPECT_THROW(rt::ident::write_frf_mat("/nonexistent-dir/x.mat", frf), std::runtime_error);
  model.pop_back();
  EXPECT_THROW(rt::ident::write_frf_mat(path, frf, model), std::invalid_argument);
}
