"""ppf_tracker."""
