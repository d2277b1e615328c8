# Google Benchmark programs, one per subsystem, named bench_*. They measure; they never assert.
function(qusi_bench name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE qusi_contact qusi_geom benchmark::benchmark_main)
  qusi_target_warnings(${name})
endfunction()

qusi_bench(bench_contact bench_contact.cpp)
# Box2D's b2CollidePolygons beside collision_force, through the cross-check adapter (the only
# code that includes Box2D).
target_link_libraries(bench_contact PRIVATE qusi_box2d_crosscheck)
qusi_bench(bench_sheet bench_sheet.cpp)
target_link_libraries(bench_sheet PRIVATE qusi_cases qusi_integrators qusi_core)

# A plain program, not a Google Benchmark: it prints the halo table of docs/scaling.md.
add_executable(bench_halo bench_halo.cpp)
target_include_directories(bench_halo PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_halo PRIVATE qusi_cases qusi_core qusi_geom)
target_compile_definitions(bench_halo PRIVATE QUSI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
qusi_target_warnings(bench_halo)
