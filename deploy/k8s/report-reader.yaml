# A pod that mounts the mission's report claim, to copy the report out after the Jobs completed
# (docs/deployment.md, "On a real cluster"):
#   kubectl apply -f deploy/k8s/report-reader.yaml
#   kubectl wait --for=condition=Ready pod/ecoflight-report-reader
#   kubectl cp ecoflight-report-reader:/report ./report
#   kubectl delete -f deploy/k8s/report-reader.yaml
# (kube-play.sh needs none of this: it copies the report out of the mission's container.)
apiVersion: v1
kind: Pod
metadata:
  name: ecoflight-report-reader
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: report-reader
spec:
  restartPolicy: Never
  activeDeadlineSeconds: 3600
  containers:
    - name: reader
      image: localhost/ecoflight:latest
      imagePullPolicy: IfNotPresent
      command: ["sleep", "3600"]
      volumeMounts:
        - name: report
          mountPath: /report
          readOnly: true
  volumes:
    - name: report
      persistentVolumeClaim:
        claimName: ecoflight-report
