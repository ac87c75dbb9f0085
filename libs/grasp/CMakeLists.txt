# grasp layer. The verifier part (wrist-webcam HOG + LibSVM grasp check, thesis §6.3.3, §7.3.2)
# lives in verifier*/hog*/svm*/loo* files; the operation database (thesis §5.4) in operation_db.cpp.
# OpenCV and libsvm stay private: no public header includes them.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs objdetect)
find_path(LIBSVM_INCLUDE_DIR libsvm/svm.h REQUIRED)
# libsvm is linked statically and whole: PCL's libpcl_ml (pulled in by perception's
# segmentation) exports its own patched libsvm with a different svm_model layout, and a binary
# with both would otherwise call PCL's svm_train through our header (garbage models, crashes)
find_library(LIBSVM_STATIC_LIBRARY NAMES libsvm.a REQUIRED)

trackpick_library(grasp
  SOURCES
    src/grasp_check.cpp
    src/hog_features.cpp
    src/skew_estimator.cpp
    src/svm_model.cpp
    src/svm_train.cpp
    src/loo_eval.cpp
    src/verifier_dataset.cpp
    src/verifier_image.cpp
    src/verifier_pipeline.cpp
    src/verifier_synthetic.cpp
    src/operation_db.cpp
    src/outline_angle.cpp
  PUBLIC_DEPS trackpick::common trackpick::hal
  PRIVATE_DEPS ${OpenCV_LIBS} "$<LINK_LIBRARY:WHOLE_ARCHIVE,${LIBSVM_STATIC_LIBRARY}>" nlohmann_json::nlohmann_json)
target_include_directories(trackpick_grasp SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS} ${LIBSVM_INCLUDE_DIR})
