# SPDX-License-Identifier: MIT
# The fuzz targets (README.md here). In every build: cuberelief_fuzz_replay, and one ctest test per
# target that replays its seed corpus (corpus/TARGET) and the inputs that once crashed or
# misbehaved (regressions/TARGET), each checked for its outcome. With -DCUBERELIEF_FUZZ=ON (clang): the libFuzzer binaries
# fuzz_TARGET, which scripts/fuzz.sh runs.
set(CUBERELIEF_FUZZ_TARGETS off ply obj stl ccr camera gate scene)

add_library(cuberelief_fuzz_targets STATIC fuzz_targets.cpp)
target_include_directories(cuberelief_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cuberelief_fuzz_targets PUBLIC cuberelief_warnings cuberelief::core
  cuberelief::reference)  # the scene reader

add_executable(cuberelief_fuzz_replay replay_main.cpp)
target_link_libraries(cuberelief_fuzz_replay PRIVATE cuberelief_warnings cuberelief_fuzz_targets)

# The seeds are valid files of their format and must load; each regression input must end as
# regressions/outcomes.txt records (loaded, or refused as bad input).
foreach(t IN LISTS CUBERELIEF_FUZZ_TARGETS)
  add_test(NAME FuzzReplay.${t} COMMAND cuberelief_fuzz_replay ${t}
    --seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
    --recorded ${CMAKE_CURRENT_SOURCE_DIR}/regressions/outcomes.txt
      ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
  set_tests_properties(FuzzReplay.${t} PROPERTIES LABELS fuzz TIMEOUT 300
    ENVIRONMENT "${CUBERELIEF_TEST_ENVIRONMENT}")
endforeach()

if(CUBERELIEF_FUZZ)
  foreach(t IN LISTS CUBERELIEF_FUZZ_TARGETS)
    add_executable(fuzz_${t} fuzz_main.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE CUBERELIEF_FUZZ_TARGET="${t}")
    target_link_libraries(fuzz_${t} PRIVATE cuberelief_warnings cuberelief_fuzz_targets)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
