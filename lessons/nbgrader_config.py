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
c.Execute.timeout = 300  # (nbgrader validate and others that still run a kernel)

# Autograde grades each check cell from the notebook's source, with the answer in a locked-down process of its
# own, instead of running the submission in one kernel beside the checker (cylplan.lessons.autograde).
from nbconvert.preprocessors import ClearMetadataPreprocessor  # noqa: E402
from nbgrader.preprocessors import (AssignLatePenalties, CheckCellMetadata, IgnorePattern,  # noqa: E402
                                    LimitOutput, SaveAutoGrades)

from cylplan.lessons.autograde import GradeChecks  # noqa: E402

c.GradeChecks.course_dir = c.CourseDirectory.root  # its .cylplan-grading-seed: the random cases that grade
c.Autograde.autograde_preprocessors = [GradeChecks, IgnorePattern, ClearMetadataPreprocessor, LimitOutput,
                                       SaveAutoGrades, AssignLatePenalties, CheckCellMetadata]
