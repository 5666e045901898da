# bench_plant links the plant physics library (hf_plant_model, plant_sim/model). Without it
# (HF_BUILD_PLANT=OFF) the program still builds and reports one failing set-up.
foreach(t ${HF_BENCH_TARGETS})
  if(TARGET hf_plant_model)
    target_link_libraries(${t} PRIVATE hf_plant_model)
  else()
    target_compile_definitions(${t} PRIVATE HF_BENCH_NO_PLANT=1)
  endif()
endforeach()
