# A quadsim campaign as a Kubernetes Indexed Job: one pod per shard, each a plain
# `quadsim campaign` process; Kubernetes sets JOB_COMPLETION_INDEX (0 .. completions-1) and
# quadsim takes the shard count from --shards (keep it equal to `completions`).
#
#   kubectl apply -f deploy/k8s_campaign_job.yaml
#   kubectl wait --for=condition=complete job/quadsim-rotor-loss --timeout=2h
#   # then, in any pod or machine that mounts the volume:
#   quadsim campaign merge /results/rotor_loss
#
# Every pod writes into the same ReadWriteMany volume (`quadsim-results`): each run's result is
# its own file (temp file + rename), so pods never touch each other's files, and a pod that is
# restarted resumes its shard (--resume) instead of flying it again. The image must contain the
# quadsim binary and the campaign's files (here under /opt/quadsim, the project's checkout).
apiVersion: batch/v1
kind: Job
metadata:
  name: quadsim-rotor-loss
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  maxFailedIndexes: 8
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: quadsim
          image: registry.example.invalid/quadsim:latest
          workingDir: /opt/quadsim
          command: ["quadsim", "campaign", "assets/campaigns/rotor_loss.toml",
                    "--out", "/results/rotor_loss", "--shards", "8", "--jobs", "2", "--resume"]
          resources:
            requests: { cpu: "2", memory: 256Mi }
            limits: { cpu: "2", memory: 512Mi }
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: quadsim-results
