# Post-processes fastddsgen 2.3's ecoflight.cxx (cmake -P, FILE=<path>): every generated default
# constructor calls registerecoflightTypes(), which adds the TypeObjects of all the IDL's types to
# Fast DDS' TypeObjectFactory (26 lookups under its mutex, with memcmp of TypeIdentifiers) every
# time a sample object is made: perf showed it in every received and every published sample of the
# lockstep (issue 11). The registration is idempotent, so once per type is enough: each call
# becomes a function-local static (thread-safe initialisation, then one guard check per call).
file(READ "${FILE}" text)
set(call "    registerecoflightTypes();")
string(FIND "${text}" "${call}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "register_once.cmake: no '${call}' in ${FILE}: fastddsgen's output changed, check this step")
endif()
string(REPLACE "${call}"
  "    static const bool ecoflight_types_registered = (registerecoflightTypes(), true);  // once (idl/register_once.cmake)\n    (void)ecoflight_types_registered;"
  text "${text}")
file(WRITE "${FILE}" "${text}")
