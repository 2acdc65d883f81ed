#pragma once
// Internal to granair_io: RAII ownership of HDF5 identifiers and checked wrappers around the
// HDF5 C calls the results writer and reader need.
//
// Errors: every wrapper checks the HDF5 return value and throws core::Error with the message
//   "<file>: cannot <action> <object path>: <innermost HDF5 error description>"
// HDF5's own printing of its error stack is switched off (per thread: the Debian build is
// thread-safe, so H5Eset_auto2 settings are thread-local); call quiet_errors() at the top of
// every public entry point before the first HDF5 call.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/core/check.hpp"

namespace granair::io::h5 {

// Owns one HDF5 identifier and closes it with the matching H5?close on destruction.
// A default-constructed or moved-from Handle owns nothing (id < 0).
class Handle {
  public:
    using Closer = herr_t (*)(hid_t);

    Handle() = default;
    Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
    ~Handle() { reset(); }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    Handle(Handle&& other) noexcept : id_(other.id_), closer_(other.closer_) { other.id_ = -1; }
    Handle& operator=(Handle&& other) noexcept;

    hid_t get() const { return id_; }
    bool valid() const { return id_ >= 0; }
    // Closes now and returns the HDF5 status (>= 0 on success); a no-op returning 0 when empty.
    herr_t close();
    // Closes, ignoring failure (destructor path).
    void reset() { (void)close(); }

  private:
    hid_t id_ = -1;
    Closer closer_ = nullptr;
};

// Switches off HDF5's automatic error printing for the calling thread (idempotent, cheap).
void quiet_errors();

// The innermost description on the calling thread's HDF5 error stack ("" when empty); clears
// the stack.
std::string error_detail();

// Throws core::Error "<file>: cannot <action> <object>: <HDF5 detail>".
[[noreturn]] void fail(const std::string& file, std::string_view action, std::string_view object,
                       core::SourceLocation where = core::SourceLocation::current());

// Throws via fail() if status < 0.
void check_status(herr_t status, const std::string& file, std::string_view action,
                  std::string_view object,
                  core::SourceLocation where = core::SourceLocation::current());

// Wraps a freshly returned identifier: throws via fail() if id < 0, else owns it.
Handle own(hid_t id, Handle::Closer closer, const std::string& file, std::string_view action,
           std::string_view object, core::SourceLocation where = core::SourceLocation::current());

// "/a" + "b" -> "/a/b"; "/" + "b" -> "/b".
std::string join(std::string_view parent, std::string_view name);

// Element types stored in results.h5, always little-endian in the file.
enum class Type { f64, u64, i64 };
hid_t mem_type(Type type);   // H5T_NATIVE_DOUBLE / _UINT64 / _INT64
hid_t file_type(Type type);  // H5T_IEEE_F64LE / H5T_STD_U64LE / H5T_STD_I64LE

// --- Writing. `file` is the file path used in messages, `path` the object's full path. ---

// A group under loc. With track_order, links are tracked in creation order (read back in the
// order written).
Handle create_group(hid_t loc, const std::string& name, bool track_order, const std::string& file,
                    const std::string& path);

// A contiguous dataset of the given shape, written from data (which may be null when the shape
// has no elements).
void write_dataset(hid_t loc, const std::string& name, Type type, const std::vector<hsize_t>& dims,
                   const void* data, const std::string& file, const std::string& path);

// Attribute on obj: a scalar when count == 0, else a 1-D array of count elements.
void write_attribute(hid_t obj, const std::string& name, Type type, std::size_t count,
                     const void* data, const std::string& file, const std::string& path);

// An extendible, chunked 1-D float64 dataset of length 0.
Handle create_extendible(hid_t loc, const std::string& name, const std::string& file,
                         const std::string& path);

// Appends one value to a 1-D extendible float64 dataset currently holding `size` values.
void append_value(hid_t dataset, hsize_t size, double value, const std::string& file,
                  const std::string& path);

// --- Reading. ---

bool link_exists(hid_t loc, const std::string& path);
Handle open_group(hid_t loc, const std::string& path, const std::string& file);
Handle open_dataset(hid_t loc, const std::string& path, const std::string& file);
// Link names in a group: in creation order if the group tracks it, else by name.
std::vector<std::string> link_names(hid_t group, const std::string& file, const std::string& path);
std::size_t link_count(hid_t group, const std::string& file, const std::string& path);
std::vector<hsize_t> dataset_dims(hid_t dataset, const std::string& file, const std::string& path);
// Reads the whole dataset, converted to mem_type, into out (which holds every element).
void read_dataset(hid_t dataset, Type type, void* out, const std::string& file,
                  const std::string& path);
// Reads an attribute of exactly `count` elements (scalar attributes count as 1).
void read_attribute(hid_t obj, const std::string& name, Type type, std::size_t count, void* out,
                    const std::string& file, const std::string& path);

}  // namespace granair::io::h5
