# CI gate: check every asset against the project's rules and fail the build on any error. Nothing
# is written; the run's exit code is the verdict (0 pass, 1 some file failed, 2 bad config), and
# --report FILE.json has every finding per file. In CI, point it at the assets:
#
#   skelpipe run pipeline/ci-validate.yaml --input 'assets/**/*.glb' --report validate.json
#
# (`skelpipe validate assets --rules pipeline/rules/ci-rules.yaml --format junit -o validate.xml` is the
# same gate as a one-shot verb, with a JUnit report CI servers display per file.)
version: 1
inputs: ["../fixtures"]
on_error: continue
stages:
  - load: {}
  - validate:
      rules: rules/ci-rules.yaml
      fail_on: error
