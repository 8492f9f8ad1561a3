# libFuzzer harnesses (UNIHM_FUZZ=ON, clang): one executable per reader of outside data, fuzz_<name>,
# seeded from corpus/<name>/ (tests/fuzz/make_seeds.py writes it). scripts/fuzz.sh builds and runs them.
file(GLOB UNIHM_FUZZ_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${UNIHM_FUZZ_SRC})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE unihm_reports)  # every reader of outside data lives at or below reports/
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endforeach()
