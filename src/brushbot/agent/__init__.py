"""The trained painter at paint time: what a policy file holds, what its actor observes and how
it paints a batch bundle by bundle. The policy planner paints with it; the trainer (``learning``)
builds on it."""
