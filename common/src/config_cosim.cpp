// Schema section: see ecoflight/cosim_config.hpp.
#include "schema.hpp"

namespace ecoflight::schema {

void add_cosim(SchemaBuilder&) {}

}  // namespace ecoflight::schema
