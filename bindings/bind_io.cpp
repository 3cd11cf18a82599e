// bindings/bind_io.cpp - quavctl.write_csv: a recording written as CSV text in C++.
//
// The harness writes every flight's recording (timeseries.csv: ~30,000 rows x 83 columns)
// for its users. numpy.savetxt formats it row by row in Python, holding the GIL: about a
// second per flight, most of `reproduce`'s flight phase. This writes the same bytes
// (%.9g, ',' between values, '\n' after each row, a header row of the column names; nan,
// inf and -inf as Python writes them) with the GIL released, so flights written in
// parallel threads do not queue for it. The file appears complete or not at all: the text
// goes to PATH.tmp, which then replaces PATH.
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>
#include <vector>

#include "common.hpp"

namespace quavctl_py {

namespace {

/// %.9g of a finite value, or Python's nan / inf / -inf, appended at p; returns the end.
char* put_value(char* p, char* end, double v) {
  if (std::isnan(v)) {
    std::memcpy(p, "nan", 3);
    return p + 3;
  }
  if (std::isinf(v)) {
    if (v < 0) *p++ = '-';
    std::memcpy(p, "inf", 3);
    return p + 3;
  }
  // std::to_chars with a precision formats as std::printf("%.9g") does (C++17 [charconv])
  return std::to_chars(p, end, v, std::chars_format::general, 9).ptr;
}

/// Write the table; returns 0 or the errno of the failing call.
int write_table(const std::string& path, const std::string& header, const double* data, std::size_t rows,
                std::size_t cols) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return errno ? errno : EIO;
  std::vector<char> line(cols * 32 + 2);  // a %.9g value takes at most 16 characters
  bool ok = std::fwrite(header.data(), 1, header.size(), f) == header.size();
  for (std::size_t r = 0; ok && r < rows; ++r) {
    char* p = line.data();
    char* end = line.data() + line.size();
    for (std::size_t c = 0; c < cols; ++c) {
      if (c) *p++ = ',';
      p = put_value(p, end, data[r * cols + c]);
    }
    *p++ = '\n';
    ok = std::fwrite(line.data(), 1, std::size_t(p - line.data()), f) == std::size_t(p - line.data());
  }
  int err = ok ? 0 : (errno ? errno : EIO);
  if (std::fclose(f) != 0 && !err) err = errno ? errno : EIO;
  if (!err && std::rename(tmp.c_str(), path.c_str()) != 0) err = errno ? errno : EIO;
  if (err) std::remove(tmp.c_str());
  return err;
}

}  // namespace

void bind_io(py::module_& m) {
  m.def(
      "write_csv",
      [](const std::string& path, const std::vector<std::string>& columns,
         const py::array_t<double, py::array::c_style | py::array::forcecast>& data) {
        if (data.ndim() != 2 || std::size_t(data.shape(1)) != columns.size())
          throw py::value_error("data of shape (" + std::to_string(data.ndim() > 0 ? data.shape(0) : 0) + ", " +
                                std::to_string(data.ndim() > 1 ? data.shape(1) : 0) + ") does not match " +
                                std::to_string(columns.size()) + " columns");
        std::string header;
        for (std::size_t i = 0; i < columns.size(); ++i) header += (i ? "," : "") + columns[i];
        header += '\n';
        const double* p = data.data();
        const std::size_t rows = std::size_t(data.shape(0)), cols = columns.size();
        int err = 0;
        {
          py::gil_scoped_release release;
          err = write_table(path, header, p, rows, cols);
        }
        if (err) {
          errno = err;
          PyErr_SetFromErrnoWithFilename(PyExc_OSError, path.c_str());
          throw py::error_already_set();
        }
      },
      py::arg("path"), py::arg("columns"), py::arg("data"),
      "Write `data` (rows x len(columns)) to `path` as CSV: a header row of the column names, then "
      "each row's values as %.9g (nan, inf, -inf as Python writes them), ',' between values; the "
      "bytes numpy.savetxt(path, data, fmt='%.9g', delimiter=',', header=..., comments='') writes. "
      "The GIL is released while writing; OSError if the file cannot be written.");
}

}  // namespace quavctl_py
