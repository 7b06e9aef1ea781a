# nbval collects the notebooks under lessons/ (`make test` passes it the folder). The released student versions
# are left to tests/test_course.py, which runs each of them in a fresh kernel and checks more than nbval does
# (every check says "not attempted", no stderr, every figure a picture): running them twice only costs time.
collect_ignore_glob = ["release/*"]
