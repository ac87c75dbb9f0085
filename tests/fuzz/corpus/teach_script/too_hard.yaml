mode: translation
steps:
  - {push: [300, 0, 0], for_s: 1}
