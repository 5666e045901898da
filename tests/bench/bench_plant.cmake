# bench_plant links the plant physics library (hf_plant_model, plant_sim/model).
foreach(t ${HF_BENCH_TARGETS})
  if(TARGET hf_plant_model)
    target_link_libraries(${t} PRIVATE hf_plant_model)
  endif()
endforeach()
