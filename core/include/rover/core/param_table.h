// Parameters by the names files and flags use: a table of fields per parameter struct, and a
// type-erased block of one struct's values that code which does not know the struct (a scenario
// reader, `--set`, a method registry) can set, read, compare and validate by name.
//
// Values are in file units (angles in degrees); the structs hold radians.
//
//   const std::vector<Field<MyParams>>& MyFields() {
//     static const std::vector<Field<MyParams>> f = {
//         Real(&MyParams::height, {"height", false, "m", 0, 10, true, false, "step height"})};
//     return f;
//   }
//   FieldParams<MyParams> block(MyParams{}, &MyFields);   // a ParamBlock
#ifndef ROVER_CORE_PARAM_TABLE_H_
#define ROVER_CORE_PARAM_TABLE_H_

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rover {

// One parameter as files name it. The range is in file units and is the parameter's own; the
// struct's Validate() adds the limits that depend on other parameters (map.omega < cell_size^2
// / 12, controller.v_min < v_max, ...).
struct ParamInfo {
  std::string_view name;
  bool integer = false;
  std::string_view unit;  // in files: "m", "deg", "m^2", "s", "m^2/s", "m/s", "m/s^2" or ""
  double lo = 0, hi = 0;  // the range: lo < or <= value < or <= hi
  bool lo_open = false, hi_open = false;
  std::string_view what;  // one line: what it is
};

// Degrees in files, radians in structs. DegreesFromRadians picks, among the doubles nearest
// rad / (pi / 180), one that RadiansFromDegrees maps back to exactly `rad`, so a struct written
// to a file and read back is identical (plain division can be one ulp off).
double RadiansFromDegrees(double deg);
double DegreesFromRadians(double rad);

// One parameter of struct P: a double or an int member, and whether files give it in degrees.
template <typename P>
struct Field {
  ParamInfo info;
  double P::*real = nullptr;
  int P::*integer = nullptr;
  bool degrees = false;
};

template <typename P>
Field<P> Real(double P::*m, ParamInfo info, bool degrees = false) {
  return {info, m, nullptr, degrees};
}
template <typename P>
Field<P> Integer(int P::*m, ParamInfo info) {
  info.integer = true;
  return {info, nullptr, m, false};
}

template <typename P>
const Field<P>* FindField(const std::vector<Field<P>>& fields, std::string_view name) {
  for (const Field<P>& f : fields) {
    if (f.info.name == name) return &f;
  }
  return nullptr;
}

// Sets one parameter from its file value (an integer parameter takes it as is: the caller has
// checked it is integral). False when `name` is not in the table.
template <typename P>
bool SetField(P& p, const std::vector<Field<P>>& fields, std::string_view name, double value) {
  const Field<P>* f = FindField(fields, name);
  if (f == nullptr) return false;
  if (f->integer != nullptr) {
    p.*f->integer = static_cast<int>(value);
  } else {
    p.*f->real = f->degrees ? RadiansFromDegrees(value) : value;
  }
  return true;
}

// One parameter's file value. Throws std::out_of_range for a name not in the table.
template <typename P>
double GetField(const P& p, const std::vector<Field<P>>& fields, std::string_view name) {
  const Field<P>* f = FindField(fields, name);
  if (f == nullptr) throw std::out_of_range("no parameter named '" + std::string(name) + "'");
  if (f->integer != nullptr) return p.*f->integer;
  return f->degrees ? DegreesFromRadians(p.*f->real) : p.*f->real;
}

// Field-by-field exact equality.
template <typename P>
bool SameFields(const P& a, const P& b, const std::vector<Field<P>>& fields) {
  for (const Field<P>& f : fields) {
    if (f.integer != nullptr ? a.*f.integer != b.*f.integer : a.*f.real != b.*f.real) {
      return false;
    }
  }
  return true;
}

template <typename P>
std::vector<ParamInfo> InfosOf(const std::vector<Field<P>>& fields) {
  std::vector<ParamInfo> v;
  for (const Field<P>& f : fields) v.push_back(f.info);
  return v;
}

// "a, b, c": the names of a list of parameters (for messages and --help).
std::string JoinNames(const std::vector<ParamInfo>& infos);

// One struct's parameters behind their names, whatever the struct.
class ParamBlock {
 public:
  virtual ~ParamBlock() = default;
  virtual std::unique_ptr<ParamBlock> Clone() const = 0;
  // In documentation order.
  virtual const std::vector<ParamInfo>& infos() const = 0;
  // File units; false when `name` is not a parameter of the block.
  virtual bool Set(std::string_view name, double file_value) = 0;
  // File units; throws std::out_of_range for an unknown name.
  virtual double Get(std::string_view name) const = 0;
  // The struct's own Validate(): throws std::invalid_argument "Struct.name = value ... expected
  // ..." naming the parameter (param_check.h).
  virtual void Validate() const = 0;
  // Every parameter equal, exactly.
  bool SameAs(const ParamBlock& other) const;
};

// The ParamBlock of struct P (which has `void Validate() const`) through its field table.
template <typename P>
class FieldParams : public ParamBlock {
 public:
  using Table = const std::vector<Field<P>>& (*)();
  FieldParams(const P& value, Table table) : value_(value), table_(table) {}

  std::unique_ptr<ParamBlock> Clone() const override {
    return std::make_unique<FieldParams>(*this);
  }
  const std::vector<ParamInfo>& infos() const override {
    if (infos_.empty()) infos_ = InfosOf(table_());
    return infos_;
  }
  bool Set(std::string_view name, double v) override { return SetField(value_, table_(), name, v); }
  double Get(std::string_view name) const override { return GetField(value_, table_(), name); }
  void Validate() const override { value_.Validate(); }

  const P& value() const { return value_; }
  P& value() { return value_; }

 private:
  P value_;
  Table table_;
  mutable std::vector<ParamInfo> infos_;
};

// A ParamBlock with value semantics: copies clone. Empty until given a block.
class ParamValues {
 public:
  ParamValues() = default;
  explicit ParamValues(std::unique_ptr<ParamBlock> block) : block_(std::move(block)) {}
  ParamValues(const ParamValues& o) : block_(o.block_ ? o.block_->Clone() : nullptr) {}
  ParamValues& operator=(const ParamValues& o) {
    if (this != &o) block_ = o.block_ ? o.block_->Clone() : nullptr;
    return *this;
  }
  ParamValues(ParamValues&&) = default;
  ParamValues& operator=(ParamValues&&) = default;

  bool empty() const { return block_ == nullptr; }
  ParamBlock& operator*() { return *block_; }
  const ParamBlock& operator*() const { return *block_; }
  ParamBlock* operator->() { return block_.get(); }
  const ParamBlock* operator->() const { return block_.get(); }
  // The struct inside, when the block is a FieldParams<P>; else nullptr.
  template <typename P>
  const P* As() const {
    const auto* typed = dynamic_cast<const FieldParams<P>*>(block_.get());
    return typed ? &typed->value() : nullptr;
  }

  friend bool operator==(const ParamValues& a, const ParamValues& b) {
    if (a.empty() || b.empty()) return a.empty() == b.empty();
    return a->SameAs(*b);
  }

 private:
  std::unique_ptr<ParamBlock> block_;
};

}  // namespace rover

#endif  // ROVER_CORE_PARAM_TABLE_H_
