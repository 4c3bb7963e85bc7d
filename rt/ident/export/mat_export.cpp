#include "rt/ident/export/mat_export.hpp"

#include <matio.h>

#include <cctype>
#include <stdexcept>

namespace rt::ident {

namespace {

struct MatFile {
  mat_t* mat = nullptr;
  ~MatFile() {
    if (mat) Mat_Close(mat);
  }
};

void write_var(mat_t* mat, const std::string& path, const char* name, std::size_t rank, std::size_t* dims, void* data,
               bool complex, bool single = false) {
  matvar_t* v = Mat_VarCreate(name, single ? MAT_C_SINGLE : MAT_C_DOUBLE, single ? MAT_T_SINGLE : MAT_T_DOUBLE,
                              static_cast<int>(rank), dims, data, complex ? MAT_F_COMPLEX : 0);
  if (!v) throw std::runtime_error(path + ": cannot create variable " + name);
  const int rc = Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE);
  Mat_VarFree(v);
  if (rc != 0) throw std::runtime_error(path + ": cannot write variable " + name);
}

void write_complex(mat_t* mat, const std::string& path, const char* name, const std::vector<Matrix4cd>& m) {
  const std::size_t n = m.size();
  std::vector<double> re(16 * n), im(16 * n);
  for (std::size_t k = 0; k < n; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) {
        re[i + 4 * j + 16 * k] = m[k](i, j).real();
        im[i + 4 * j + 16 * k] = m[k](i, j).imag();
      }
  mat_complex_split_t z{re.data(), im.data()};
  std::size_t dims[3] = {4, 4, n};
  write_var(mat, path, name, 3, dims, &z, true);
}

bool matlab_identifier(const std::string& name) {
  if (name.empty() || name.size() > 63 || !std::isalpha(static_cast<unsigned char>(name[0]))) return false;
  for (char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

}  // namespace

void write_samples_mat(const std::string& path, const SampleColumns& s) {
  if (s.names.size() != s.values.size())
    throw std::invalid_argument("names: " + std::to_string(s.names.size()) + " for " + std::to_string(s.values.size()) + " channels");
  for (std::size_t c = 0; c < s.names.size(); ++c) {
    if (!matlab_identifier(s.names[c]) || s.names[c] == "t_s" || s.names[c] == "sample_rate_hz")
      throw std::invalid_argument("channel '" + s.names[c] + "' is not a usable MATLAB variable name");
    if (s.values[c].size() != s.t_s.size())
      throw std::invalid_argument("channel '" + s.names[c] + "': " + std::to_string(s.values[c].size()) + " samples for " +
                                  std::to_string(s.t_s.size()) + " times");
  }
  MatFile file;
  file.mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  if (!file.mat) throw std::runtime_error(path + ": cannot create .mat file");
  std::size_t dims[2] = {s.t_s.size(), 1};
  write_var(file.mat, path, "t_s", 2, dims, const_cast<double*>(s.t_s.data()), false);
  double rate = s.sample_rate_hz;
  std::size_t one[2] = {1, 1};
  write_var(file.mat, path, "sample_rate_hz", 2, one, &rate, false);
  for (std::size_t c = 0; c < s.names.size(); ++c)
    write_var(file.mat, path, s.names[c].c_str(), 2, dims, const_cast<float*>(s.values[c].data()), false, true);
}

void write_frf_mat(const std::string& path, const std::vector<FrfPoint>& frf, const std::vector<Matrix4cd>& model) {
  if (!model.empty() && model.size() != frf.size())
    throw std::invalid_argument("model: " + std::to_string(model.size()) + " matrices for " + std::to_string(frf.size()) + " frequencies");
  MatFile file;
  file.mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  if (!file.mat) throw std::runtime_error(path + ": cannot create .mat file");
  const std::size_t n = frf.size();
  std::vector<double> f(n);
  std::vector<Matrix4cd> g(n), s(n);
  std::vector<double> coh(16 * n);
  for (std::size_t k = 0; k < n; ++k) {
    f[k] = frf[k].frequency_hz;
    g[k] = frf[k].plant;
    s[k] = frf[k].input_sensitivity;
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) coh[i + 4 * j + 16 * k] = frf[k].coherence(i, j);
  }
  std::size_t fdims[2] = {n, 1};
  write_var(file.mat, path, "frequency_hz", 2, fdims, f.data(), false);
  write_complex(file.mat, path, "G", g);
  write_complex(file.mat, path, "S_i", s);
  std::size_t cdims[3] = {4, 4, n};
  write_var(file.mat, path, "coherence", 3, cdims, coh.data(), false);
  if (!model.empty()) write_complex(file.mat, path, "G_model", model);
}

}  // namespace rt::ident
