# bench_plant links the plant physics library (hf_plant_model, plant_sim/model); without it
# (HF_BUILD_PLANT=OFF) the program is left out (tests/bench/README.md, HF_BENCH_DISABLE).
if(NOT TARGET hf_plant_model)
  set(HF_BENCH_DISABLE ON)
endif()
foreach(t ${HF_BENCH_TARGETS})
  if(TARGET hf_plant_model)
    target_link_libraries(${t} PRIVATE hf_plant_model)
  endif()
endforeach()
