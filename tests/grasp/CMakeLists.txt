trackpick_test(grasp_verifier_test
  SOURCES hog_features_test.cpp svm_train_test.cpp loo_eval_test.cpp verifier_dataset_test.cpp
          verifier_model_test.cpp skew_estimator_test.cpp
          outline_angle_test.cpp
  DEPS trackpick::grasp nlohmann_json::nlohmann_json
  TIMEOUT 180)
trackpick_test(grasp_operation_db_test SOURCES operation_db_test.cpp DEPS trackpick::grasp trackpick::sim TIMEOUT 60)
