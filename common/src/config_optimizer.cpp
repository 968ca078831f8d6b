// Schema section: see ecoflight/optimizer_config.hpp.
#include "schema.hpp"

namespace ecoflight::schema {

void add_optimizer(SchemaBuilder&) {}

}  // namespace ecoflight::schema
