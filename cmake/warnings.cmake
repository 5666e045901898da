# Warnings are errors everywhere (conventions.md, "Build").
set(HF_C_WARNINGS
    -Wall -Wextra -Wpedantic -Werror
    -Wconversion -Wsign-conversion -Wdouble-promotion -Wshadow -Wundef -Wcast-align
    -Wmissing-prototypes -Wstrict-prototypes -Wfloat-conversion -Wvla)
set(HF_CXX_WARNINGS
    -Wall -Wextra -Wpedantic -Werror -Wshadow -Wundef -Wcast-align -Wnon-virtual-dtor
    -Wdouble-promotion -Wfloat-conversion)

# hf_target_warnings(<target>): apply the project's warning set to one target's own sources.
function(hf_target_warnings tgt)
  target_compile_options(${tgt} PRIVATE
      $<$<COMPILE_LANGUAGE:C>:${HF_C_WARNINGS}>
      $<$<COMPILE_LANGUAGE:CXX>:${HF_CXX_WARNINGS}>)
endfunction()
