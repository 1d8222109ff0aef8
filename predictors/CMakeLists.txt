# Predictor models (MLPs and the PD plant law): Eigen only, for the online monitor.
add_library(pcid_models activation.cc causal_mlp.cc kernels_sse2.cc kernels_avx2.cc
                        kernels_avx512.cc flow_matching.cc mlp.cc selective_predict.cc)
# The wider kernels run only where the processor has them (runtime dispatch, activation.cc). No
# fused multiply-adds anywhere: they would change the bits (kernels_avx512.cc). g++ 12 warns
# falsely inside its own avx512fintrin.h (_mm512_undefined_pd reads as uninitialized).
set_source_files_properties(kernels_avx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-ffp-contract=off")
set_source_files_properties(
  kernels_avx512.cc
  PROPERTIES COMPILE_OPTIONS
             "-mavx512f;-ffp-contract=off;$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>")
target_include_directories(pcid_models PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_models PUBLIC Eigen3::Eigen PRIVATE pcid_warnings)

# Their fits: Ceres cost functions and solvers.
add_library(pcid_predictors adam_fit.cc causal_fit.cc fit.cc flow_matching_fit.cc levenberg_marquardt.cc mlp_cost.cc mlp_float.cc plant_fit.cc solve.cc)
target_include_directories(pcid_predictors PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_predictors PUBLIC pcid_models Eigen3::Eigen Ceres::ceres pcid_stats
                                      PRIVATE pcid_warnings)
