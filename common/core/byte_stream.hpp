#pragma once
// ByteWriter / ByteReader: a solver's state as one flat byte string, for checkpoints (the
// nodes' save_state / restore_state). Values are written as their in-memory bytes (the nodes
// and the coordinator run on little-endian machines; a checkpoint is read back by the same
// build, which the manifest checks), vectors and matrices with their sizes first. A reader
// that runs past the end, or finds another tag than it expects, throws core::InputError naming
// the part: a damaged or foreign blob is refused, never half-read.
//
// Both have operator()(x) and matrix(m), writing or reading x, so one function template that
// walks a solver's state serves both directions (save: a ByteWriter; restore: a ByteReader).
#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "common/core/check.hpp"

namespace granair::core {

class ByteWriter {
  public:
    template <class T>
    void put(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
    }
    // A four-character mark before each part, so a reader out of step says where.
    void tag(const char (&t)[5]) { out_.append(t, 4); }
    // Vectors of plain values, or of Eigen fixed-size types (Vec3, structs of them), which are
    // bytes in memory though the type trait does not say so.
    template <class T>
    void put(const std::vector<T>& v) {
        put<std::uint64_t>(v.size());
        if (!v.empty()) out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    }
    template <class Derived>
    void put_matrix(const Eigen::PlainObjectBase<Derived>& m) {
        put<std::int64_t>(m.rows());
        put<std::int64_t>(m.cols());
        if (m.size() > 0)
            out_.append(reinterpret_cast<const char*>(m.data()),
                        static_cast<std::size_t>(m.size()) * sizeof(typename Derived::Scalar));
    }
    void put_string(const std::string& s) {
        put<std::uint64_t>(s.size());
        out_ += s;
    }
    std::string take() { return std::move(out_); }

    template <class T>
    void operator()(const T& v) {
        put(v);
    }
    template <class M>
    void matrix(const M& m) {
        put_matrix(m);
    }

  private:
    std::string out_;
};

class ByteReader {
  public:
    ByteReader(const std::string& bytes, std::string what)
        : bytes_(bytes), what_(std::move(what)) {}

    template <class T>
    T get() {
        static_assert(std::is_trivially_copyable_v<T>);
        T v;
        std::memcpy(&v, take(sizeof(T)), sizeof(T));
        return v;
    }
    template <class T>
    void get(T& v) {
        v = get<T>();
    }
    void tag(const char (&t)[5]) {
        const char* p = take(4);
        check_input(std::memcmp(p, t, 4) == 0, what_, ": expected part '", t, "' at byte ",
                    pos_ - 4, ", found other bytes (a damaged or foreign state)");
    }
    template <class T>
    void get(std::vector<T>& v) {
        const auto n = get<std::uint64_t>();
        check_input(n <= (bytes_.size() - pos_) / sizeof(T), what_, ": a vector of ", n,
                    " values runs past the end of the state (truncated?)");
        v.resize(n);
        const char* from = take(n * sizeof(T));
        if (n > 0) std::memcpy(static_cast<void*>(v.data()), from, n * sizeof(T));
    }
    template <class Derived>
    void get_matrix(Eigen::PlainObjectBase<Derived>& m) {
        using S = typename Derived::Scalar;
        const auto rows = get<std::int64_t>(), cols = get<std::int64_t>();
        check_input(rows >= 0 && cols >= 0 &&
                        static_cast<std::uint64_t>(rows) * static_cast<std::uint64_t>(cols) <=
                            (bytes_.size() - pos_) / sizeof(S),
                    what_, ": a ", rows, " x ", cols,
                    " matrix runs past the end of the state (truncated?)");
        m.resize(rows, cols);
        const auto bytes = static_cast<std::size_t>(rows * cols) * sizeof(S);
        const char* from = take(bytes);
        if (bytes > 0) std::memcpy(m.data(), from, bytes);
    }
    std::string get_string() {
        const auto n = get<std::uint64_t>();
        check_input(n <= bytes_.size() - pos_, what_, ": a string runs past the end (truncated?)");
        return std::string(take(n), n);
    }
    template <class T>
    void operator()(T& v) {
        get(v);
    }
    template <class M>
    void matrix(M& m) {
        get_matrix(m);
    }

    bool done() const { return pos_ == bytes_.size(); }
    void expect_end() const {
        check_input(done(), what_, ": ", bytes_.size() - pos_,
                    " bytes left over after the state (another format?)");
    }

  private:
    const char* take(std::size_t n) {
        check_input(n <= bytes_.size() - pos_, what_, ": the state ends at byte ", bytes_.size(),
                    ", ", n, " more were expected (truncated?)");
        const char* p = bytes_.data() + pos_;
        pos_ += n;
        return p;
    }
    const std::string& bytes_;
    std::string what_;
    std::size_t pos_ = 0;
};

}  // namespace granair::core
