# Vision benchmarks (make bench): hsv_threshold + blob_detect against OpenCV's cvtColor + inRange +
# SimpleBlobDetector on the same synthetic frames.
graspflow_bench(bench_blobs SOURCES bench_blobs.cpp
                LIBS graspflow_stages_vision opencv_imgproc opencv_features2d nlohmann_json::nlohmann_json)
