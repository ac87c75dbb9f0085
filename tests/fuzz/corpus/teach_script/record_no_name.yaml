steps:
  - {record: }
  - {wait_s: .nan}
