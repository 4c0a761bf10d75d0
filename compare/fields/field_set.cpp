#include "compare/fields/field_set.hpp"

#include <stdexcept>

namespace silo {

const Field& FieldSet::at(const std::string& name) const {
  auto it = fields.find(name);
  if (it == fields.end()) throw std::out_of_range("field '" + name + "' is not in the field set");
  return it->second;
}

}  // namespace silo
