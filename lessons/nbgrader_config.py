"""nbgrader's configuration for the cylplan course: this folder is the course directory.

source/   the instructor's notebooks, with solutions (### BEGIN SOLUTION / ### END SOLUTION)
release/  the student versions, written by `make assignments` and committed
The grading folders (submitted/, autograded/, feedback/) and gradebook.db stay out of git.
"""

import os

c = get_config()  # noqa: F821 - provided by nbgrader when it loads this file
c.CourseDirectory.course_id = "cylplan"
c.CourseDirectory.root = os.path.dirname(os.path.abspath(__file__))
c.ClearSolutions.code_stub = {"python": "# YOUR CODE HERE\nraise NotImplementedError()"}
c.Execute.timeout = 300
