from scenarios.experiments.ir_direction import bench_ir_window_classify

BENCHMARKS = {"ir_window_classify": bench_ir_window_classify}
