"""Suites of training and evaluation jobs: the spec, budgets, jobs and their identity, the results store, the
workers and executors that run jobs, the runner that orders them, and the suites shipped with deniednav."""
